"""The monitor behind `jointdep explore`'s record takes from the log what belief_node holds but it never received.

A maxce_node killed right after publishing an observation may have delivered it to belief_node (which
logged it) but not to the monitor, and its restart does not publish again what belief_node holds: the
record must still list that step, in the log's order.
"""

from __future__ import annotations

import io
import re
from pathlib import Path

import pytest

from jointdep_core.belief import Belief
from jointdep_core.observation_log import append_observations
from jointdep_core.observations import Observation
from jointdep_core.world import World, load_world
from jointdep_msgs.msg import DependencyBelief, LockingObservation
from jointdep_node.processes import find_executable
from jointdep_node.qos import BELIEF_HISTORY, observation_qos, state_qos
from jointdep_node.readiness import NOT_HEARD, ReadinessWatch
from jointdep_ros.conversions import belief_to_msg, observation_to_msg
from jointdep_ros.explore_run import Exploration, ExploreMonitor, ExploreSettings
from jointdep_ros.errors import ExploreError
from support import RosProbe

NAMESPACE = 'monitored'


def _observation(step: int, locked: bool) -> Observation:
    return Observation(step=step, joint='drawer', locked=locked, positions={'drawer': 0.0, 'key': 0.1 * step},
                       source='sim', exploration='e1')


def _exploration_on(world: World, logged: list[Observation], tmp_path: Path,
                     namespace: str) -> tuple[Exploration, io.StringIO]:
    """An exploration of `world` whose log already holds `logged`, printing to the returned buffer."""
    log = tmp_path / 'obs.jsonl'
    append_observations(log, logged)
    settings = ExploreSettings(strategy='maxce', objective='kl', use_changepoints=False, actions=len(logged), seed=0,
                               candidates=10, oracle='sim', log=log, run_dir=tmp_path, timeout=60.0,
                               namespace=namespace)
    out = io.StringIO()
    return Exploration(world, settings, out=out), out


def test_observations_the_monitor_never_received_are_taken_from_the_log_in_its_order(
        ros_probe: RosProbe, ros_namespace: str) -> None:
    logged = [_observation(1, True), _observation(2, False), _observation(3, True)]
    monitor = ExploreMonitor(f'{ros_namespace}/{NAMESPACE}')
    try:
        publisher = ros_probe.node.create_publisher(LockingObservation, f'{NAMESPACE}/jointdep/observations',
                                                    observation_qos())
        received = [logged[0], logged[2]]           # step 2 reached belief_node only
        assert ros_probe.spin_until(lambda: publisher.get_subscription_count() > 0, 30.0)

        def seen() -> bool:
            monitor.spin(0.05)
            return len(monitor.observations) == len(received)

        for observation in received:
            publisher.publish(observation_to_msg(observation))
        assert ros_probe.spin_until(seen, 30.0)
        assert [m.step for m in monitor.observations] == [1, 3]

        taken = monitor.complete_from(logged)
        assert taken == [logged[1]]
        assert [(m.step, m.locked) for m in monitor.observations] == [(1, True), (2, False), (3, True)]
        assert [t is None for t in monitor.arrivals] == [False, True, False]
        assert dict(zip(monitor.observations[1].names, monitor.observations[1].positions)) == logged[1].positions
        assert monitor.complete_from(logged) == []  # complete: nothing more to take
    finally:
        monitor.close()


def test_steps_published_before_the_monitor_matched_are_taken_from_the_log_and_printed_with_their_belief(
        ros_probe: RosProbe, ros_namespace: str, tmp_path: Path) -> None:
    world = load_world('pr2_cabinet')
    logged = [_observation(1, True), _observation(2, False), _observation(3, True)]
    exploration, out = _exploration_on(world, logged, tmp_path, f'{ros_namespace}/late')
    monitor = exploration._monitor = ExploreMonitor(f'{ros_namespace}/late')
    try:
        publisher = ros_probe.node.create_publisher(DependencyBelief, 'late/jointdep/belief',
                                                    state_qos(BELIEF_HISTORY))
        belief = Belief(world)
        publisher.publish(belief_to_msg(belief))
        for observation in logged:           # the observations themselves never reach the monitor
            belief.extend([observation])
            publisher.publish(belief_to_msg(belief))

        def holds_every_belief() -> bool:
            monitor.spin(0.05)
            return monitor.latest is not None and monitor.latest.observations == len(logged)

        assert ros_probe.spin_until(holds_every_belief, 30.0)
        exploration._catch_up()
        exploration._print_progress()
        assert [m.step for m in monitor.observations] == [1, 2, 3]
        lines = out.getvalue().splitlines()
        assert lines[0].startswith('note       3 observation(s) (step 1, 2, 3) reached belief_node but not')
        steps = [line for line in lines if line.startswith('step')]
        assert [line.split()[1] for line in steps] == ['1/3', '2/3', '3/3']
        last = monitor.after(2)
        assert last is not None and f'entropy {last.entropy_sum:.3f}' in steps[-1]
        exploration._catch_up()              # complete: nothing more is taken or printed
        assert out.getvalue().splitlines() == lines
    finally:
        monitor.close()



def test_beliefs_lost_with_a_belief_node_killed_before_the_monitor_heard_it_are_named_not_shifted(
        ros_probe: RosProbe, ros_namespace: str, tmp_path: Path) -> None:
    """A belief_node SIGKILLed before the monitor matched it takes its beliefs along; the restarted one publishes
    from the count it reloads. The monitor of a new log must keep counting from 0 and say what is missing."""
    world = load_world('pr2_cabinet')
    logged = [_observation(1, True), _observation(2, False), _observation(3, True)]
    exploration, out = _exploration_on(world, logged, tmp_path, f'{ros_namespace}/restarted')
    monitor = exploration._monitor = ExploreMonitor(f'{ros_namespace}/restarted', base=0)
    try:
        publisher = ros_probe.node.create_publisher(DependencyBelief, 'restarted/jointdep/belief',
                                                    state_qos(BELIEF_HISTORY))
        belief = Belief(world)
        published = {}
        for count, observation in enumerate(logged, start=1):
            belief.extend([observation])
            if count >= 2:                   # the beliefs after 0 and 1 died with the first belief_node
                published[count] = belief_to_msg(belief)
                publisher.publish(published[count])

        def holds_the_last_belief() -> bool:
            monitor.spin(0.05)
            return monitor.latest is not None and monitor.latest.observations == len(logged)

        assert ros_probe.spin_until(holds_the_last_belief, 30.0)
        assert monitor.base == 0
        exploration._catch_up()
        exploration._print_progress()
        lines = out.getvalue().splitlines()
        assert any(line.startswith('warning    the beliefs after observations 1-1 were never received')
                   for line in lines), lines
        steps = [line for line in lines if line.startswith('step')]
        assert [line.split()[1] for line in steps] == ['1/3', '2/3', '3/3']
        for line, count in zip(steps, (2, 2, 3)):
            assert f'entropy {published[count].entropy_sum:.3f}' in line, (line, count)
    finally:
        monitor.close()


def test_maxce_node_waits_for_as_many_observation_subscribers_as_it_is_told(processes, ros_probe: RosProbe) -> None:
    """Observations are volatile: maxce_node starts only once belief_node and jointdep explore's monitor listen."""
    proc = processes.start([str(find_executable('jointdep_ros', 'maxce_node')), '--ros-args',
                            '-p', 'observers:=2', '-p', 'server_wait:=600.0'], name='maxce_node')

    readiness = ReadinessWatch(ros_probe.node, ['maxce_node'])

    def waits_for_subscribers(count: str) -> bool:
        waiting = readiness.waiting().get('maxce_node', [])
        return NOT_HEARD not in waiting and any(re.fullmatch(rf'2 subscribers of \S*/jointdep/observations \(has '
                                                             rf'{count}\)', what) for what in waiting)

    ros_probe.node.create_subscription(LockingObservation, 'jointdep/observations', lambda _: None,
                                       observation_qos())
    assert ros_probe.spin_until(lambda: waits_for_subscribers('1'), 60.0), readiness.describe()
    ros_probe.node.create_subscription(LockingObservation, 'jointdep/observations', lambda _: None,
                                       observation_qos())
    # then it waits only for the rest of the graph
    assert ros_probe.spin_until(lambda: 'maxce_node' in readiness.waiting() and not waits_for_subscribers(r'\d+'),
                                60.0), readiness.describe()
    assert proc.poll() is None


def test_the_monitor_ignores_and_counts_observations_and_beliefs_of_another_exploration(
        ros_probe: RosProbe, ros_namespace: str, tmp_path: Path) -> None:
    """A second graph on the same topics (another exploration id) must not become steps of this run's record."""
    world = load_world('pr2_cabinet')
    settings = ExploreSettings(strategy='maxce', objective='kl', use_changepoints=False, actions=2, seed=0,
                               candidates=10, oracle='sim', log=tmp_path / 'obs.jsonl', run_dir=tmp_path,
                               timeout=60.0, namespace=f'{ros_namespace}/shared', exploration='e1')
    out = io.StringIO()
    exploration = Exploration(world, settings, out=out)
    monitor = exploration._monitor = ExploreMonitor(f'{ros_namespace}/shared', 'e1')
    try:
        observations = ros_probe.node.create_publisher(LockingObservation, 'shared/jointdep/observations',
                                                       observation_qos())
        beliefs = ros_probe.node.create_publisher(DependencyBelief, 'shared/jointdep/belief',
                                                  state_qos(BELIEF_HISTORY))
        assert ros_probe.spin_until(lambda: observations.get_subscription_count() > 0, 30.0)
        other = Observation(step=1, joint='key', locked=False, positions={'drawer': 0.0, 'key': 0.2},
                            source='sim', exploration='e2')
        mine = [_observation(1, True), _observation(2, False)]
        belief = Belief(world)
        belief.extend([other])
        foreign_belief = belief_to_msg(belief)
        foreign_belief.exploration = 'e2'
        own_belief = belief_to_msg(Belief(world))
        own_belief.exploration = 'e1'
        # one publisher per topic keeps the order: the foreign message of each topic arrives before the own one
        beliefs.publish(foreign_belief)
        beliefs.publish(own_belief)
        for observation in [other, *mine]:
            observations.publish(observation_to_msg(observation))

        def has_its_own() -> bool:
            monitor.spin(0.05)
            return len(monitor.observations) == len(mine) and monitor.latest is not None

        assert ros_probe.spin_until(has_its_own, 30.0)
        assert [(m.exploration, m.step, m.joint) for m in monitor.observations] == [('e1', 1, 'drawer'),
                                                                                    ('e1', 2, 'drawer')]
        assert monitor.latest.exploration == 'e1' and monitor.latest.observations == 0
        assert list(monitor.beliefs) == [0]
        assert monitor.foreign == 2
        with pytest.raises(ExploreError, match=r"another graph is on the names of this one .*1 message of another "
                                               r"exploration than 'e1' on \S*/shared/jointdep/belief"):
            exploration._check_alone()       # a run that took them stops, never ends as completed
    finally:
        monitor.close()
