"""The probe on the real pybullet simulation: agrees with the ground truth, puts the furniture back, and fails clearly.

Also the batch driver's answers: the probe as the oracle, and answer flips that are seeded by the
episode and told to the belief (or not).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from jointdep_core.belief import Belief
from jointdep_core.explorer import Query
from jointdep_core.probe import ProbeDecision, ProbeFailure, ProbeFailureKind, ProbeSettings
from jointdep_core.world import World, load_world
from jointdep_sim.experiment.configuration import Configuration, OracleKind, OracleSettings
from jointdep_sim.experiment.driver import SimulationDriver
from jointdep_sim.experiment.episode import run_episode
from jointdep_sim.experiment.errors import ExperimentError
from jointdep_sim.experiment.probing import probe_simulation
from jointdep_sim.simulation import Simulation
from jointdep_sim.ticks import Ticker

TAB2 = ('cupboard_with_handle', 'cupboard_with_lock', 'drawer_with_handle', 'drawer_with_lock', 'pr2_cabinet')
EDGE = {'revolute': math.radians(2.0), 'prismatic': 0.005}
PER_WORLD = 16       # random configurations per world, every joint probed in each


def away_from_edges(world: World, rng: np.random.Generator, count: int) -> list[dict[str, float]]:
    """Random configurations with every master more than 2 deg / 5 mm from each of its lock-window ends."""
    ends: dict[str, list[float]] = {}
    for lock in world.locks:
        ends.setdefault(lock.master, []).extend(end for window in lock.free_when for end in window)
    found: list[dict[str, float]] = []
    while len(found) < count:
        config = {j.name: float(rng.uniform(j.lower, j.upper)) for j in world.joints}
        if all(abs(config[name] - end) > EDGE[world.joint(name).type] for name, e in ends.items() for end in e):
            found.append(config)
    return found


def _probe_all(world: World, configs: list[dict[str, float]]) -> list[tuple[str, bool, object, float]]:
    """(joint, truth, outcome, largest displacement of any joint afterwards) of every probe."""
    results = []
    for k, config in enumerate(configs):
        with Simulation(world, seed=k, configuration=config) as sim:
            ticker = Ticker(sim)
            for joint in world.names:
                truth = sim.locked(joint)
                before = sim.configuration()
                outcome = probe_simulation(sim, joint, ticker.tick)
                after = sim.configuration()
                results.append((joint, truth, outcome, max(abs(after[n] - before[n]) for n in before)))
    return results


@pytest.mark.parametrize('name', TAB2)
def test_probe_agrees_with_the_ground_truth_and_puts_the_furniture_back(name: str) -> None:
    world = load_world(name)
    configs = away_from_edges(world, np.random.default_rng(7), PER_WORLD)
    configs.append({j.name: j.lower for j in world.joints})       # where every episode starts: pushed upwards
    configs.append({j.name: j.upper for j in world.joints})       # at the upper limits: pushed downwards
    results = _probe_all(world, configs)
    decisions = [(joint, truth, o) for joint, truth, o, _ in results if isinstance(o, ProbeDecision)]
    assert len(decisions) == len(results), [o for *_, o, _ in results if not isinstance(o, ProbeDecision)]
    agree = [truth == o.locked for _, truth, o in decisions]
    assert np.mean(agree) >= 0.99
    assert any(truth for _, truth, _ in decisions) and not all(truth for _, truth, _ in decisions)
    for (_, _, o), ok in zip(decisions, agree):
        if not ok:
            assert o.p_wrong >= 0.1, o            # a disagreement must be reported with low confidence
        assert 0.0 < o.p_wrong < 0.5
        assert o.seconds <= 2.0, o                # simulated time from stamps
    settings = ProbeSettings()
    for joint, _, _, moved in results:
        kind = world.joint(joint).type
        assert moved <= (settings.return_tolerance_revolute if kind == 'revolute'
                         else settings.return_tolerance_prismatic), (joint, moved)


def test_probe_leaves_every_joint_within_the_controllers_tolerance_of_where_it_was() -> None:
    world = load_world('pr2_cabinet')
    with Simulation(world, configuration={'drawer': 0.2, 'key': 1.45}) as sim:
        ticker = Ticker(sim)
        before = sim.configuration()
        for joint in ('drawer', 'key', 'drawer'):
            outcome = probe_simulation(sim, joint, ticker.tick)
            assert isinstance(outcome, ProbeDecision) and not outcome.locked
        after = sim.configuration()
        linear, angular = sim.tolerances
    assert abs(after['drawer'] - before['drawer']) <= linear
    assert abs(after['key'] - before['key']) <= angular


def test_probe_that_runs_out_of_time_answers_nothing_and_still_brings_the_joint_back() -> None:
    world = load_world('pr2_cabinet')
    hurried = ProbeSettings(motion_timeout=0.05, speed_prismatic=0.01)     # the push needs 0.8 s
    with Simulation(world, configuration={'drawer': 0.1, 'key': 1.45}) as sim:
        ticker = Ticker(sim)
        outcome = probe_simulation(sim, 'drawer', ticker.tick, hurried)
        assert isinstance(outcome, ProbeFailure)
        assert outcome.kind in (ProbeFailureKind.INTERRUPTED, ProbeFailureKind.NOT_RETURNED,
                                ProbeFailureKind.NOT_STILL)
        assert 'drawer' in outcome.describe()
        gentle = ProbeSettings(speed_prismatic=0.01)
        outcome = probe_simulation(sim, 'drawer', ticker.tick, gentle)
        assert isinstance(outcome, ProbeDecision) and not outcome.locked
        assert abs(sim.configuration()['drawer'] - 0.1) <= sim.tolerances[0]


def test_probe_of_a_joint_in_motion_is_rejected_without_a_guess() -> None:
    world = load_world('pr2_cabinet')
    with Simulation(world, configuration={'drawer': 0.1, 'key': 1.45}) as sim:
        ticker = Ticker(sim)
        sim.begin_move({'key': 2.5})
        outcome = probe_simulation(sim, 'drawer', ticker.tick)
        assert isinstance(outcome, ProbeFailure) and outcome.kind is ProbeFailureKind.REJECTED
        assert 'already underway' in outcome.reason


def _answers(world: World, oracle: OracleSettings, seed: int, count: int = 200) -> list[tuple[bool, float]]:
    """(locked, p_wrong) of `count` queries of the drawer at the start (locked) by a driver with `oracle`."""
    with Simulation(world) as sim:
        driver = SimulationDriver(world, sim, Belief(world), oracle=oracle, noise=np.random.default_rng(seed))
        answers = [driver.execute(Query('drawer', 1)) for _ in range(count)]
    return [(a.locked, a.p_wrong) for a in answers]


def test_answer_noise_flips_answers_at_its_rate_from_the_episode_generator_and_tells_the_belief() -> None:
    world = load_world('pr2_cabinet')
    told = _answers(world, OracleSettings(OracleKind.SIM, 0.2, True), seed=3, count=1000)
    flipped = sum(not locked for locked, _ in told)
    assert 160 <= flipped <= 240                    # 1000 draws at 0.2: mean 200, sd 12.6
    assert {p for _, p in told} == {0.2}             # sim answers are certain: only the flips
    assert told == _answers(world, OracleSettings(OracleKind.SIM, 0.2, True), seed=3, count=1000)
    hidden = _answers(world, OracleSettings(OracleKind.SIM, 0.2, False), seed=3, count=1000)
    assert [locked for locked, _ in hidden] == [locked for locked, _ in told]
    assert {p for _, p in hidden} == {0.0}
    assert OracleSettings(OracleKind.PROBE, 0.1, True).reported(0.005) == pytest.approx(0.005 + 0.1 - 2 * 0.0005)
    with pytest.raises(ExperimentError, match=r'answer noise: need a probability in \[0, 0.5\), got 0.5'):
        OracleSettings(OracleKind.SIM, 0.5)
    with Simulation(world) as sim, pytest.raises(ExperimentError, match='answer noise needs a random generator'):
        SimulationDriver(world, sim, Belief(world), oracle=OracleSettings(OracleKind.SIM, 0.1))


def test_probe_oracle_in_the_driver_answers_like_the_truth_with_its_own_p_wrong() -> None:
    world = load_world('pr2_cabinet')
    with Simulation(world, configuration={'drawer': 0.0, 'key': 0.3}) as sim:
        driver = SimulationDriver(world, sim, Belief(world), oracle=OracleSettings(OracleKind.PROBE))
        for joint in ('drawer', 'key'):
            answer = driver.execute(Query(joint, 1))
            assert answer.locked == sim.locked(joint)
            assert answer.p_wrong == ProbeSettings().p_wrong_floor
    assert len(driver.probes) == 2


def test_episode_with_the_default_oracle_settings_is_todays_episode_bit_for_bit() -> None:
    world = load_world('pr2_cabinet')
    configuration = Configuration('maxce', True)
    before = run_episode(0, configuration, seed=0, actions=3, candidates=200, world=world)
    explicit = run_episode(0, configuration, seed=0, actions=3, candidates=200, world=world,
                           oracle=OracleSettings(OracleKind.SIM, 0.0, True))
    assert explicit.steps == before.steps
    noisy = run_episode(0, configuration, seed=0, actions=3, candidates=200, world=world,
                        oracle=OracleSettings(OracleKind.PROBE, 0.1, True))
    again = run_episode(0, configuration, seed=0, actions=3, candidates=200, world=world,
                        oracle=OracleSettings(OracleKind.PROBE, 0.1, True))
    assert noisy.steps == again.steps                      # deterministic from the episode's seeds
    assert all(line['p_wrong'] is None or 0.09 < line['p_wrong'] < 0.11 for line in noisy.steps[1:])
