"""validation: every check of incoming messages, its Rejection kind and reason, and the stream clock."""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState

from jointdep_core.observations import Observation
from jointdep_core.world import load_world
from jointdep_msgs.msg import JointSegmentation, LockingObservation
from jointdep_ros.validation import (
    JointRules, JointStateSample, NearLimits, Rejection, RejectionKind, StampVerdict, StreamClock,
    UnknownNames,
    WrenchSample, stamp_seconds, validate_joint_name, validate_joint_state, validate_observation,
    validate_segmentation, validate_wrench,
)

WORLD = load_world('pr2_cabinet')          # drawer [0, 0.35] m, key [0, 3.1416] rad
RULES = JointRules.from_world(WORLD)


def _state(names: list[str], positions: list[float], velocities: list[float] | None = None,
           efforts: list[float] | None = None, t: float = 12.5) -> JointState:
    msg = JointState(name=names, position=positions, velocity=velocities or [], effort=efforts or [])
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int(round((t - int(t)) * 1e9))
    return msg


def _rejected(result: Any, kind: RejectionKind, *fragments: str) -> None:
    assert isinstance(result, Rejection), result
    assert result.kind is kind, result
    for fragment in fragments:
        assert fragment in result.reason, result.reason
    assert '\n' not in result.reason


# --- JointState --------------------------------------------------------------------------------

def test_a_good_joint_state_gives_the_known_joints_and_ignores_the_robots_own() -> None:
    msg = _state(['r_elbow_flex_joint', 'key', 'drawer'], [0.3, 1.5, 0.1], [0.0, 0.5, 0.0], [1.0, 2.0, 3.0])
    sample = validate_joint_state(msg, RULES)
    assert isinstance(sample, JointStateSample)
    assert sample.stamp == pytest.approx(12.5)
    assert sample.names == ('key', 'drawer') and sample.ignored == ('r_elbow_flex_joint',)
    np.testing.assert_array_equal(sample.positions, [1.5, 0.1])
    np.testing.assert_array_equal(sample.velocities, [0.5, 0.0])
    np.testing.assert_array_equal(sample.efforts, [2.0, 3.0])
    assert sample.as_dict() == {'key': 1.5, 'drawer': 0.1}


def test_empty_velocity_and_effort_are_allowed_as_in_ros() -> None:
    sample = validate_joint_state(_state(['drawer'], [0.2]), RULES)
    assert isinstance(sample, JointStateSample)
    assert sample.velocities is None and sample.efforts is None


def test_without_rules_every_name_is_taken() -> None:
    sample = validate_joint_state(_state(['a', 'b'], [5.0, -7.0]))
    assert isinstance(sample, JointStateSample) and sample.names == ('a', 'b')


def test_positions_slightly_outside_the_limits_are_clipped_far_outside_rejected() -> None:
    sample = validate_joint_state(_state(['drawer', 'key'], [-0.01, 3.16]), RULES)
    assert isinstance(sample, JointStateSample)
    np.testing.assert_array_equal(sample.positions, [0.0, WORLD.joint('key').upper])
    _rejected(validate_joint_state(_state(['drawer', 'key'], [0.1, 40.0]), RULES), RejectionKind.OUTSIDE_LIMITS,
              'position[1] (key) is 40', 'outside its limits [0, 3.1416] by more than 0.05')
    tight = JointRules.from_world(WORLD, tolerance=0.001)
    _rejected(validate_joint_state(_state(['drawer'], [-0.01]), tight), RejectionKind.OUTSIDE_LIMITS, 'position[0]')


def test_measured_positions_near_the_limits_are_kept_as_reported() -> None:
    keep = JointRules.from_world(WORLD, near_limits=NearLimits.KEEP)
    sample = validate_joint_state(_state(['drawer', 'key'], [-0.01, 3.16]), keep)
    assert isinstance(sample, JointStateSample)
    np.testing.assert_array_equal(sample.positions, [-0.01, 3.16])
    _rejected(validate_joint_state(_state(['drawer', 'key'], [0.1, 40.0]), keep), RejectionKind.OUTSIDE_LIMITS,
              'position[1] (key) is 40')


@pytest.mark.parametrize(('msg', 'kind', 'fragment'), [
    (_state([], []), RejectionKind.EMPTY, 'name is empty'),
    (_state(['drawer', 'key'], [0.1]), RejectionKind.LENGTH_MISMATCH, '2 names but 1 positions'),
    (_state(['drawer'], [0.1], [0.0, 1.0]), RejectionKind.LENGTH_MISMATCH, '1 names but 2 velocity values'),
    (_state(['drawer'], [0.1], None, [1.0, 2.0]), RejectionKind.LENGTH_MISMATCH, '1 names but 2 effort values'),
    (_state(['drawer', 'drawer'], [0.1, 0.2]), RejectionKind.DUPLICATE_NAME, "name[1] 'drawer' appears twice"),
    (_state(['', 'key'], [0.1, 0.2]), RejectionKind.MALFORMED_NAME, "name[0] '' is not a joint name"),
    (_state([' key'], [0.1]), RejectionKind.MALFORMED_NAME, 'name[0]'),
    (_state(['lid'], [0.1]), RejectionKind.UNKNOWN_NAME, "name 'lid' is not a joint of this world"),
    (_state(['drawer', 'key'], [0.1, math.nan]), RejectionKind.NON_FINITE, 'position[1] (key) is nan'),
    (_state(['drawer', 'key'], [0.1, 0.2], [0.0, math.inf]), RejectionKind.NON_FINITE, 'velocity[1] (key) is inf'),
    (_state(['drawer'], [0.1], None, [-math.inf]), RejectionKind.NON_FINITE, 'effort[0] (drawer)'),
    (_state(['drawer'], [1e300]), RejectionKind.OUT_OF_RANGE, 'position[0] (drawer) is 1e+300, beyond +-1000'),
    (_state(['drawer'], [0.1], [1e308]), RejectionKind.OUT_OF_RANGE, 'velocity[0] (drawer)'),
])
def test_bad_joint_states_are_rejected_with_their_kind_and_field(msg: JointState, kind: RejectionKind,
                                                                fragment: str) -> None:
    _rejected(validate_joint_state(msg, RULES), kind, fragment)


def test_unknown_names_can_be_refused_outright() -> None:
    strict = JointRules.from_world(WORLD, unknown=UnknownNames.REJECT)
    _rejected(validate_joint_state(_state(['drawer', 'arm'], [0.1, 0.0]), strict), RejectionKind.UNKNOWN_NAME,
              "'arm'")


def test_an_unknown_joints_bad_value_does_not_reject_the_known_ones() -> None:
    sample = validate_joint_state(_state(['drawer', 'arm'], [0.1, math.nan]), RULES)
    assert isinstance(sample, JointStateSample) and sample.names == ('drawer',)


def test_a_bad_stamp_is_rejected() -> None:
    msg = _state(['drawer'], [0.1])
    msg.header.stamp.sec = -5
    _rejected(validate_joint_state(msg, RULES), RejectionKind.BAD_STAMP, 'header.stamp sec=-5')
    assert stamp_seconds(SimpleNamespace(sec=1, nanosec=1_500_000_000)) == Rejection(
        RejectionKind.BAD_STAMP, 'header.stamp sec=1 nanosec=1500000000 is not a time')


class _Untouchable:
    """A sequence that knows its length but fails the test if any element is looked at."""

    def __init__(self, length: int) -> None:
        self.length = length

    def __len__(self) -> int:
        return self.length

    def __getitem__(self, index: Any) -> Any:
        raise AssertionError('an element of an oversized message was looked at')

    def __iter__(self) -> Any:
        raise AssertionError('an oversized message was iterated')

    def __array__(self, *args: Any, **kwargs: Any) -> Any:
        raise AssertionError('an oversized message was converted to an array')


def test_an_oversized_joint_state_is_refused_by_its_length_without_looking_at_an_element() -> None:
    header = JointState().header
    for field in ('name', 'position', 'velocity', 'effort'):
        arrays = {'name': [], 'position': [], 'velocity': [], 'effort': []}
        arrays[field] = _Untouchable(100_000)
        msg = SimpleNamespace(header=header, **arrays)
        _rejected(validate_joint_state(msg, RULES), RejectionKind.OVERSIZED, '100000 entries', 'more than 1000')
    # and the real message type with 100,000 names
    big = JointState(name=[f'j{i}' for i in range(100_000)], position=[0.0] * 100_000)
    _rejected(validate_joint_state(big, RULES), RejectionKind.OVERSIZED)


def test_the_bound_on_names_is_a_setting() -> None:
    msg = _state(['a', 'b', 'c'], [0.0, 0.0, 0.0])
    _rejected(validate_joint_state(msg, JointRules(max_names=2)), RejectionKind.OVERSIZED, 'more than 2')
    assert isinstance(validate_joint_state(msg, JointRules(max_names=3)), JointStateSample)


# --- WrenchStamped -----------------------------------------------------------------------------

def _wrench(force: tuple[float, float, float] = (1.0, 2.0, 3.0),
            torque: tuple[float, float, float] = (0.1, 0.2, 0.3)) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 7, 250_000_000
    msg.header.frame_id = 'r_wrist_roll_link'
    msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = force
    msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z = torque
    return msg


def test_a_good_wrench_gives_its_vectors() -> None:
    sample = validate_wrench(_wrench())
    assert isinstance(sample, WrenchSample)
    assert sample.stamp == 7.25 and sample.frame_id == 'r_wrist_roll_link'
    np.testing.assert_array_equal(sample.force, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(sample.torque, [0.1, 0.2, 0.3])


@pytest.mark.parametrize(('msg', 'kind', 'fragment'), [
    (_wrench(force=(1.0, math.nan, 0.0)), RejectionKind.NON_FINITE, 'wrench.force.y is nan'),
    (_wrench(torque=(0.0, 0.0, -math.inf)), RejectionKind.NON_FINITE, 'wrench.torque.z is -inf'),
    (_wrench(force=(1e308, 0.0, 0.0)), RejectionKind.OUT_OF_RANGE, 'wrench.force.x is 1e+308, beyond +-1e+06'),
    (_wrench(torque=(0.0, -2e6, 0.0)), RejectionKind.OUT_OF_RANGE, 'wrench.torque.y'),
])
def test_bad_wrenches_are_rejected(msg: WrenchStamped, kind: RejectionKind, fragment: str) -> None:
    _rejected(validate_wrench(msg), kind, fragment)


def test_the_wrench_bounds_are_settings() -> None:
    _rejected(validate_wrench(_wrench(force=(50.0, 0.0, 0.0)), max_force=10.0), RejectionKind.OUT_OF_RANGE,
              'beyond +-10')
    assert isinstance(validate_wrench(_wrench(torque=(5.0, 0.0, 0.0)), max_torque=10.0), WrenchSample)


# --- LockingObservation ------------------------------------------------------------------------

def _observation(**fields: Any) -> LockingObservation:
    values: dict[str, Any] = {'step': 3, 'joint': 'drawer', 'locked': True, 'names': ['key', 'drawer'],
                              'positions': [1.4, 0.0], 'source': 'sim', 'exploration': 'run1', 'p_wrong': 0.0}
    values.update(fields)
    return LockingObservation(**values)


def test_a_good_observation_becomes_the_core_observation() -> None:
    observation = validate_observation(_observation(p_wrong=0.1, index=1), RULES)
    assert observation == Observation(3, 'drawer', True, {'key': 1.4, 'drawer': 0.0}, 'sim', 'run1', 0.1, 1)


def test_observation_positions_within_the_tolerance_are_clipped() -> None:
    observation = validate_observation(_observation(positions=[3.17, -0.02]), RULES)
    assert isinstance(observation, Observation)
    assert observation.positions == {'key': WORLD.joint('key').upper, 'drawer': 0.0}


@pytest.mark.parametrize(('fields', 'kind', 'fragment'), [
    ({'joint': 'door'}, RejectionKind.UNKNOWN_NAME, "joint 'door' is not a joint of this world (known: drawer, key)"),
    ({'joint': ''}, RejectionKind.MALFORMED_NAME, "joint '' is not a joint name"),
    ({'names': [], 'positions': []}, RejectionKind.EMPTY, "the observation of 'drawer' has no configuration"),
    ({'positions': [1.4]}, RejectionKind.LENGTH_MISMATCH, '2 names but 1 positions'),
    ({'names': ['drawer', 'drawer']}, RejectionKind.DUPLICATE_NAME, "names[1] 'drawer' appears twice"),
    ({'names': ['drawer'], 'positions': [0.0]}, RejectionKind.MISSING_NAME, 'names lacks key'),
    ({'names': ['lid', 'drawer']}, RejectionKind.UNKNOWN_NAME, "names: 'lid' is not a joint of this world"),
    ({'positions': [math.nan, 0.0]}, RejectionKind.NON_FINITE, 'positions[0] (key) is nan'),
    ({'positions': [1.4, 2.0]}, RejectionKind.OUTSIDE_LIMITS, 'positions[1] (drawer) is 2, outside its limits'),
    ({'positions': [1e9, 0.0]}, RejectionKind.OUT_OF_RANGE, 'positions[0] (key)'),
    ({'p_wrong': 0.5}, RejectionKind.BAD_PROBABILITY, 'p_wrong is 0.5, outside [0, 0.5)'),
    ({'p_wrong': -0.1}, RejectionKind.BAD_PROBABILITY, 'p_wrong'),
])
def test_bad_observations_are_rejected(fields: dict[str, Any], kind: RejectionKind, fragment: str) -> None:
    _rejected(validate_observation(_observation(**fields), RULES), kind, fragment)


def test_an_observation_must_give_the_observed_joints_own_position_even_without_a_world() -> None:
    _rejected(validate_observation(_observation(names=['key'], positions=[1.0])), RejectionKind.MISSING_NAME,
              "names lacks 'drawer' itself")
    assert isinstance(validate_observation(_observation(names=['drawer', 'arm'], positions=[0.1, 90.0])),
                      Observation)


def test_an_oversized_observation_is_refused_by_its_length() -> None:
    msg = SimpleNamespace(joint='drawer', names=_Untouchable(5000), positions=_Untouchable(5000), p_wrong=0.0)
    _rejected(validate_observation(msg, RULES), RejectionKind.OVERSIZED, '5000 entries')


# --- JointSegmentation -------------------------------------------------------------------------

KEY_BINS = {'key': 180, 'drawer': 70}


def _segmentation(**fields: Any) -> JointSegmentation:
    values: dict[str, Any] = {'joint': 'key', 'lower': 0.0, 'upper': math.pi, 'bin_width': math.pi / 180,
                              'border_probability': [0.01] * 180, 'samples': 12}
    values.update(fields)
    return JointSegmentation(**values)


def test_a_good_segmentation_becomes_the_core_segmentation() -> None:
    segmentation = validate_segmentation(_segmentation(), KEY_BINS)
    assert not isinstance(segmentation, Rejection)
    assert segmentation.joint == 'key' and segmentation.bins == 180 and segmentation.samples == 12


@pytest.mark.parametrize(('fields', 'kind', 'fragment'), [
    ({'joint': 'lid'}, RejectionKind.UNKNOWN_NAME, "joint 'lid'"),
    ({'border_probability': []}, RejectionKind.EMPTY, 'border_probability is empty'),
    ({'border_probability': [0.01] * 179}, RejectionKind.WRONG_BINS,
     '179 border probabilities, but lower, upper and bin_width make 180 bins'),
    ({'bin_width': math.pi / 90, 'border_probability': [0.01] * 90}, RejectionKind.WRONG_BINS,
     "90 bins, but this world's 'key' has 180"),
    ({'upper': -1.0}, RejectionKind.WRONG_BINS, 'is not a grid'),
    ({'bin_width': math.nan}, RejectionKind.WRONG_BINS, 'is not a grid'),
    ({'bin_width': 1e-9}, RejectionKind.OVERSIZED, 'gives more than 100000 bins'),
    ({'border_probability': [0.01] * 100 + [1.5] + [0.01] * 79}, RejectionKind.BAD_PROBABILITY,
     'border_probability[100] is 1.5, outside [0, 1]'),
    ({'border_probability': [math.nan] + [0.01] * 179}, RejectionKind.BAD_PROBABILITY, 'border_probability[0]'),
    ({'border_probability': [-0.1] + [0.01] * 179}, RejectionKind.BAD_PROBABILITY, 'border_probability[0]'),
])
def test_bad_segmentations_are_rejected(fields: dict[str, Any], kind: RejectionKind, fragment: str) -> None:
    _rejected(validate_segmentation(_segmentation(**fields), KEY_BINS), kind, fragment)


def test_an_oversized_segmentation_is_refused_by_its_length() -> None:
    msg = SimpleNamespace(joint='key', border_probability=_Untouchable(10**7), lower=0.0, upper=1.0, bin_width=1.0)
    _rejected(validate_segmentation(msg), RejectionKind.OVERSIZED, '10000000 bins')


# --- names and counts --------------------------------------------------------------------------

def test_joint_names_are_checked_for_shape_and_membership() -> None:
    assert validate_joint_name('key', WORLD.names) == 'key'
    _rejected(validate_joint_name('x' * 300, None), RejectionKind.MALFORMED_NAME, "'xxxx")
    _rejected(validate_joint_name(3, None), RejectionKind.MALFORMED_NAME, 'joint 3 is not a joint name')
    _rejected(validate_joint_name('key\n', None), RejectionKind.MALFORMED_NAME)


# --- StreamClock -------------------------------------------------------------------------------

def _kinds(results: list[StampVerdict | Rejection]) -> list[str]:
    return [r.value if isinstance(r, StampVerdict) else r.kind.value for r in results]


def test_increasing_stamps_are_accepted_and_equal_ones_dropped() -> None:
    clock = StreamClock()
    assert _kinds(clock.run([1.0, 1.001, 1.002, 1.002])) == ['accepted'] * 3 + ['out_of_order']
    assert clock.last == 1.002 and clock.streams == 1
    assert StreamClock(allow_equal=True).run([1.0, 1.0]) == [StampVerdict.ACCEPTED] * 2


def test_one_sample_far_in_the_future_is_dropped_and_the_stream_goes_on() -> None:
    clock = StreamClock(horizon=5.0)
    results = clock.run([100.0, 100.001, 1e6 + 100.0, 100.002, 100.003])
    assert _kinds(results) == ['accepted', 'accepted', 'future_stamp', 'accepted', 'accepted']
    assert isinstance(results[2], Rejection)
    assert 'header.stamp 1000100.000000 is 999999.999 s after the last sample (100.001000)' in results[2].reason
    assert clock.last == 100.003 and clock.streams == 1


def test_a_single_straggler_from_the_past_is_dropped() -> None:
    clock = StreamClock()
    results = clock.run([102.0, 102.1, 100.0, 102.2])
    assert _kinds(results) == ['accepted', 'accepted', 'out_of_order', 'accepted']
    assert isinstance(results[2], Rejection) and 'is not after the last sample (102.100000)' in results[2].reason


def test_a_clock_jump_back_starts_a_new_stream_instead_of_dropping_forever() -> None:
    clock = StreamClock(confirm=3)
    restart = [0.001 * k for k in range(1, 6)]        # a simulator restarted at t = 0
    results = clock.run([500.0, 500.001, *restart])
    assert _kinds(results) == ['accepted', 'accepted', 'out_of_order', 'out_of_order', 'new_stream',
                               'accepted', 'accepted']
    assert clock.last == pytest.approx(0.005) and clock.streams == 2


def test_a_looping_bag_starts_a_new_stream_every_loop() -> None:
    clock = StreamClock(confirm=2)
    loop = [10.0 + 0.01 * k for k in range(50)]
    results = clock.run(loop * 3)
    assert sum(r is StampVerdict.NEW_STREAM for r in results) == 2
    assert sum(isinstance(r, Rejection) for r in results) == 2     # the first sample of each later loop
    assert clock.streams == 3


def test_a_stray_first_sample_in_the_future_is_overruled_by_the_real_stream() -> None:
    clock = StreamClock()
    results = clock.run([1e6, 20.0, 20.001, 20.002, 20.003])
    assert _kinds(results) == ['accepted', 'out_of_order', 'out_of_order', 'new_stream', 'accepted']


def test_a_forward_jump_of_the_whole_stream_is_followed() -> None:
    clock = StreamClock(horizon=1.0)
    results = clock.run([1.0, 1.1, 50.0, 50.1, 50.2, 50.3])
    assert _kinds(results) == ['accepted', 'accepted', 'future_stamp', 'future_stamp', 'new_stream', 'accepted']


def test_interleaved_strays_do_not_make_a_new_stream() -> None:
    clock = StreamClock(confirm=3)
    results = clock.run([10.0, 1e6, 10.1, 1e6 + 1, 10.2, 1e6 + 2, 10.3])
    assert [r for r in results if isinstance(r, StampVerdict)] == [StampVerdict.ACCEPTED] * 4
    assert clock.streams == 1


def test_reset_and_bad_stamps() -> None:
    clock = StreamClock()
    clock.run([5.0, 6.0])
    clock.reset()
    assert clock.check(1.0) is StampVerdict.NEW_STREAM
    _rejected(clock.check(math.nan), RejectionKind.BAD_STAMP, 'header.stamp nan is not a time')
    _rejected(clock.check(-1.0), RejectionKind.BAD_STAMP)
    with pytest.raises(ValueError, match='horizon: expected a positive number of seconds, got 0'):
        StreamClock(horizon=0)
    with pytest.raises(ValueError, match='confirm: expected an integer >= 1, got 0'):
        StreamClock(confirm=0)
