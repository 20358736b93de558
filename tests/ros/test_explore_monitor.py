"""The monitor behind `jointdep explore`'s record takes from the log what belief_node holds but it never received.

A maxce_node killed right after publishing an observation may have delivered it to belief_node (which
logged it) but not to the monitor, and its restart does not publish again what belief_node holds: the
record must still list that step, in the log's order.
"""

from __future__ import annotations

from jointdep_core.observations import Observation
from jointdep_msgs.msg import LockingObservation
from jointdep_node.qos import observation_qos
from jointdep_ros.conversions import observation_to_msg
from jointdep_ros.explore_run import ExploreMonitor
from support import RosProbe

NAMESPACE = 'monitored'


def _observation(step: int, locked: bool) -> Observation:
    return Observation(step=step, joint='drawer', locked=locked, positions={'drawer': 0.0, 'key': 0.1 * step},
                       source='sim', exploration='e1')


def test_observations_the_monitor_never_received_are_taken_from_the_log_in_its_order(ros_probe: RosProbe) -> None:
    logged = [_observation(1, True), _observation(2, False), _observation(3, True)]
    monitor = ExploreMonitor(NAMESPACE)
    try:
        publisher = ros_probe.node.create_publisher(LockingObservation, f'/{NAMESPACE}/jointdep/observations',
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
