"""FeltStream pairs robot states with the F/T samples of their period, however late the wrench stream comes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from jointdep_core.kinematics import FurnitureChain, KinematicsError, Proprioception, RobotModel
from jointdep_core.world import load_world
from jointdep_sim.pr2_mover import Pr2Mover
from jointdep_sim.pr2_robot import Pr2World

from geometry_msgs.msg import WrenchStamped
from rclpy.serialization import serialize_message

from jointdep_ros.proprioception_node import FeltStream, parse_calibration, parse_wrench_cdr


def _record(seed: int, speed: float = 1.5) -> tuple[Pr2World, list[tuple[float, dict[str, float]]],
                                                    list[tuple[float, np.ndarray]]]:
    """A key turn (at `speed` on average [rad/s]) in pybullet: robot states every 10 ms and every F/T sample."""
    world = load_world('pr2_cabinet')
    sim = Pr2World(world, seed=seed)
    states = [(sim.time, sim.robot_positions())]
    wrench: list[tuple[float, np.ndarray]] = []
    mover = Pr2Mover(sim)
    trajectory = mover.planner.plan(sim.robot_positions(), mover.felt(), {'key': 1.5}, linear_velocity=0.1,
                                    angular_velocity=speed)
    sim.follow(trajectory.joints, trajectory.times[1:].tolist(), trajectory.positions[1:].tolist())
    while sim.following:
        samples = sim.step(10)
        wrench += [(float(t), np.concatenate([f, m])) for t, f, m in zip(samples.t, samples.force, samples.torque)]
        states.append((sim.time, sim.robot_positions()))
    return sim, states, wrench


def _stream(sim: Pr2World) -> FeltStream:
    return FeltStream(Proprioception(RobotModel(sim.robot_description), FurnitureChain(sim.world)), {})


def _in_order(sim: Pr2World, states: list, wrench: list) -> list:
    """The felt states of a stream whose F/T samples of each period arrive just before its joint state."""
    stream = _stream(sim)
    felt: list = []
    for k, (stamp, robot) in enumerate(states):
        for t, w in wrench[max(0, 10 * k - 10):10 * k]:
            stream.add_wrench(t, w[:3], w[3:])
        stream.add_state(stamp, None, robot, 0.0)
        felt += stream.ready(0.0, 10.0)
    return felt


def test_states_wait_for_a_lagging_wrench_stream_and_get_the_same_efforts() -> None:
    sim, states, wrench = _record(1)
    lagging = _stream(sim)
    first = _in_order(sim, states, wrench)
    second: list = []
    for k, (stamp, robot) in enumerate(states):
        lagging.add_state(stamp, None, robot, 0.0)             # the wrench stream is 0.3 s behind
        for t, w in wrench[max(0, 10 * k - 310):max(0, 10 * k - 300)]:
            lagging.add_wrench(t, w[:3], w[3:])
        second += lagging.ready(0.0, 10.0)
    for t, w in wrench[-300:]:
        lagging.add_wrench(t, w[:3], w[3:])
    second += lagging.ready(0.0, 10.0)
    assert len(first) == len(second) == len(states)
    np.testing.assert_allclose([f.effort for f in first[2:]], [f.effort for f in second[2:]])
    key = [f.effort[1] for f, (stamp, _) in zip(first, states) if 0.3 < f.position[1] < 1.2]
    assert np.median(key) == pytest.approx(0.05, abs=0.01)      # the key's base friction [N m]
    sim.close()


def test_states_lagging_seconds_behind_the_wrench_stream_get_the_same_efforts() -> None:
    sim, states, wrench = _record(3, speed=0.5)
    lagging = _stream(sim)
    first = _in_order(sim, states, wrench)
    second: list = []
    for t, w in wrench:                                         # a starved reader drains the F/T queue first:
        lagging.add_wrench(t, w[:3], w[3:])                     # the states come 3 s of robot time behind
    for stamp, robot in states:
        lagging.add_state(stamp, None, robot, 0.0)
        second += lagging.ready(0.0, 10.0)
    assert states[-1][0] - states[0][0] > 3.0
    assert len(first) == len(second) == len(states) and lagging.late == lagging.unfelt == 0
    np.testing.assert_allclose([f.effort for f in first[2:]], [f.effort for f in second[2:]])
    sim.close()


def test_states_whose_wrench_samples_were_lost_are_counted() -> None:
    sim, states, wrench = _record(4)
    stream = _stream(sim)
    for t, w in wrench[:100] + wrench[150:]:                    # 50 ms of samples never arrived
        stream.add_wrench(t, w[:3], w[3:])
    released = []
    for stamp, robot in states:
        stream.add_state(stamp, None, robot, 0.0)
        released += stream.ready(0.0, 10.0)
    assert len(released) == len(states) and stream.late == 0 and stream.unfelt == 5
    sim.close()


def test_a_state_without_its_wrench_is_released_after_the_wait_with_the_last_effort() -> None:
    sim, states, _ = _record(2)
    stream = _stream(sim)
    stream.add_state(states[0][0], None, states[0][1], arrived=100.0)
    assert stream.ready(100.5, 1.0) == []
    released = stream.ready(101.0, 1.0)
    assert len(released) == 1 and np.all(released[0].effort == 0.0)
    sim.close()


def test_a_restart_forgets_both_streams_so_an_earlier_clock_pairs_again() -> None:
    """After a clock jump back (the node's StreamClock says so), old and new stamps must not be paired."""
    sim, states, wrench = _record(5)
    half = len(states) // 2
    first = _in_order(sim, states[:half], wrench[:10 * half])
    stream = _stream(sim)
    for k, (stamp, robot) in enumerate(states[:half]):
        for t, w in wrench[max(0, 10 * k - 10):10 * k]:
            stream.add_wrench(t, w[:3], w[3:])
        stream.add_state(stamp, None, robot, 0.0)
        stream.ready(0.0, 10.0)
    stream.add_state(states[half][0], None, states[half][1], 0.0)     # waits for its samples: dropped below
    assert stream.restart() == 1
    back = states[0][0]                                               # the same motion again, from the old start
    again: list = []
    for k, (stamp, robot) in enumerate(states[:half]):
        for t, w in wrench[max(0, 10 * k - 10):10 * k]:
            stream.add_wrench(t, w[:3], w[3:])
        stream.add_state(stamp, None, robot, 0.0)
        again += stream.ready(0.0, 10.0)
    assert back == again[0].stamp and len(again) == len(first)
    np.testing.assert_allclose([f.effort for f in again[2:]], [f.effort for f in first[2:]])
    assert stream.unfelt == 0
    sim.close()


def test_a_state_waits_for_a_wrench_stream_that_is_behind_but_alive() -> None:
    sim, states, wrench = _record(5)
    stream = _stream(sim)
    stream.add_state(states[20][0], None, states[20][1], arrived=100.0)
    for t, w in wrench[:100]:                                   # samples keep coming, up to 0.1 s before the state
        stream.add_wrench(t, w[:3], w[3:])
    stream.heard = 104.5
    assert stream.ready(105.0, 1.0) == []                       # 5 s after it came: still waited for
    for t, w in wrench[100:210]:
        stream.add_wrench(t, w[:3], w[3:])
    stream.heard = 105.1
    released = stream.ready(105.1, 1.0)
    assert len(released) == 1 and stream.late == 0 and np.any(released[0].effort != 0.0)
    sim.close()


def test_calibration_text_is_checked_against_the_world() -> None:
    world = load_world('pr2_cabinet')
    assert parse_calibration('', world) == {}
    assert parse_calibration(' key=1.4 , drawer = 0.1', world) == {'key': 1.4, 'drawer': pytest.approx(0.1)}
    with pytest.raises(KinematicsError, match="calibration: 'lid=1' is not name=value for a joint of pr2_cabinet"):
        parse_calibration('lid=1', world)
    with pytest.raises(KinematicsError, match="calibration: key: 'x' is not a number"):
        parse_calibration('key=x', world)
    with pytest.raises(KinematicsError, match=r'calibration: key=4 is outside \[0, 3\.1416\]'):
        parse_calibration(f'key={4.0}', world)
    assert math.isfinite(parse_calibration('drawer=0.35', world)['drawer'])


@pytest.mark.parametrize('frame', ['r_wrist_roll_link', '', 'ft', 'a_frame_name_of_odd_length'])
def test_raw_wrench_parsing_matches_ros_serialization(frame: str) -> None:
    message = WrenchStamped()
    message.header.frame_id = frame
    message.header.stamp.sec, message.header.stamp.nanosec = 1797319755, 123456789
    message.wrench.force.x, message.wrench.force.y, message.wrench.force.z = 1.5, -2.25, 14.3
    message.wrench.torque.x, message.wrench.torque.y, message.wrench.torque.z = 0.05, -1.2, 0.003
    parsed = parse_wrench_cdr(serialize_message(message))
    assert parsed is not None
    assert parsed[0] == pytest.approx(1797319755.123456789, abs=1e-6)
    assert parsed[1] == (1.5, -2.25, 14.3, 0.05, -1.2, 0.003)
    message.wrench.torque.y = math.nan
    assert parse_wrench_cdr(serialize_message(message)) is None          # left to the full validation
    assert parse_wrench_cdr(b'\x01\x00' + bytes(80)) is None            # big-endian CDR: not parsed here
