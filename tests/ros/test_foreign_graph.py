"""`jointdep explore` not alone on its names: a second fake_pr2, a second exploration, another exploration's message.

Each case stops the run with an error naming what was found, the ROS domain and namespace, and the
two ways out (`--namespace`, another ROS_DOMAIN_ID); its --json record is marked failed. A run that
took messages of another graph is never reported as completed.
"""

from __future__ import annotations

import json
import os
import secrets
from pathlib import Path
from typing import Any

from jointdep_core.observations import Observation
from jointdep_node.processes import find_executable
from jointdep_node.qos import observation_qos
from jointdep_msgs.msg import LockingObservation
from jointdep_ros.conversions import observation_to_msg
from support import ProcessGroup, RosProbe, wait_until

RATE = 5
RUN_LIMIT = 300.0      # [s] a run of 12 actions takes about 20 s; a run stopped as crowded ends sooner
CROWDED = 'another graph is on the names of this one'


def _namespace() -> str:
    """A namespace of this test's own, given explicitly to every node and run (two graphs share it on purpose)."""
    return 'crowd' + secrets.token_hex(4)


def _explore(processes: ProcessGroup, tmp_path: Path, name: str, namespace: str, *extra: str) -> Any:
    return processes.start(['jointdep', 'explore', '--world', 'pr2_cabinet', '--rate', str(RATE),
                            '--candidates', '1000', '--namespace', namespace, '--run-dir', str(tmp_path / name),
                            '--log', str(tmp_path / f'{name}.jsonl'), '--json', str(tmp_path / f'{name}.json'),
                            *extra], name=name)


def _ended(processes: ProcessGroup, proc: Any) -> tuple[int, str]:
    assert wait_until(lambda: proc.poll() is not None, RUN_LIMIT), processes.output(proc)
    return proc.returncode, processes.output(proc)


def _record(tmp_path: Path, name: str) -> dict[str, Any]:
    return json.loads((tmp_path / f'{name}.json').read_text())


def _assert_stopped_as_crowded(rc: int, output: str, record: dict[str, Any], namespace: str) -> None:
    """Exit 1, the error with the domain, the namespace and both ways out, and a record marked failed."""
    domain = os.environ['ROS_DOMAIN_ID']
    assert rc == 1, output
    assert f'{CROWDED} (ROS domain {domain}, namespace /{namespace})' in output, output
    assert '--namespace NAME' in output and 'another ROS_DOMAIN_ID' in output, output
    assert 'Traceback' not in output, output
    assert record['status'] == 'failed' and CROWDED in record['error'], record.get('error')


def test_explore_beside_a_second_fake_pr2_stops_naming_the_second_server_and_the_way_out(
        processes: ProcessGroup, ros_probe: RosProbe, tmp_path: Path) -> None:
    namespace = _namespace()
    processes.start([str(find_executable('jointdep_sim', 'fake_pr2')), '--ros-args', '-r', f'__ns:=/{namespace}',
                     '-r', f'/clock:=/{namespace}/clock'], name='second_fake_pr2')
    status = f'/{namespace}/fake_pr2/move_joints/_action/status'
    assert ros_probe.spin_until(lambda: ros_probe.node.count_publishers(status) == 1, 60.0)
    proc = _explore(processes, tmp_path, 'run', namespace, '--actions', '12')
    rc, output = _ended(processes, proc)
    _assert_stopped_as_crowded(rc, output, _record(tmp_path, 'run'), namespace)
    assert (f'2 MoveJoints servers on /{namespace}/fake_pr2/move_joints' in output
            or f'2 joint state publishers on /{namespace}/joint_states' in output), output


def test_two_explorations_in_one_namespace_never_end_as_completed_with_each_other_s_messages(
        processes: ProcessGroup, tmp_path: Path) -> None:
    """The issue's case: a second exploration started beside a running one on the same names.

    Whichever sees the other first stops; one that stops before the other's nodes run may leave it alone,
    and that one completes, with no message of the other taken.
    """
    namespace = _namespace()
    first = _explore(processes, tmp_path, 'first', namespace, '--actions', '60', '--seed', '0')
    first_log = tmp_path / 'first.jsonl'
    assert wait_until(lambda: first_log.exists() and len(first_log.read_text().splitlines()) >= 2
                      or first.poll() is not None, RUN_LIMIT), processes.output(first)
    assert first.poll() is None, processes.output(first)      # its sweep is logged: it runs
    second = _explore(processes, tmp_path, 'second', namespace, '--actions', '12', '--seed', '1')
    crowded = 0
    for name, proc in (('first', first), ('second', second)):
        rc, output = _ended(processes, proc)
        record = _record(tmp_path, name)
        if rc == 0:
            assert record['status'] == 'completed' and record['foreign_messages'] == 0, (name, output)
        else:
            _assert_stopped_as_crowded(rc, output, record, namespace)
            crowded += 1
    assert crowded >= 1


def test_an_observation_of_another_exploration_stops_the_run_and_is_counted_in_its_record(
        processes: ProcessGroup, ros_probe: RosProbe, tmp_path: Path) -> None:
    namespace = _namespace()
    topic = f'/{namespace}/jointdep/observations'
    publisher = ros_probe.node.create_publisher(LockingObservation, topic, observation_qos())
    proc = _explore(processes, tmp_path, 'run', namespace, '--actions', '12')

    def monitor_matched() -> bool:
        readers = ros_probe.node.get_subscriptions_info_by_topic(topic)
        return (any(r.node_name == 'jointdep_explore_monitor' for r in readers)
                and publisher.get_subscription_count() >= len(readers))

    assert ros_probe.spin_until(lambda: monitor_matched() or proc.poll() is not None, RUN_LIMIT)
    assert proc.poll() is None, processes.output(proc)
    other = Observation(step=1, joint='key', locked=False, positions={'drawer': 0.0, 'key': 0.2}, source='sim',
                        exploration='xanotherrun00')
    publisher.publish(observation_to_msg(other))
    rc, output = _ended(processes, proc)
    record = _record(tmp_path, 'run')
    _assert_stopped_as_crowded(rc, output, record, namespace)
    assert f"1 message of another exploration than '{record['exploration']}' on {topic}" in output, output
    assert record['foreign_messages'] == 1


def test_maxce_node_started_by_jointdep_run_beside_two_fake_pr2_stops_naming_the_second_server(
        processes: ProcessGroup, ros_probe: RosProbe, ros_namespace: str) -> None:
    """No `jointdep explore` watches this graph: maxce_node's own check (as under the launch file) stops it."""
    status = f'{ros_namespace}/fake_pr2/move_joints/_action/status'
    for name in ('fake_pr2', 'second_fake_pr2'):
        processes.start([str(find_executable('jointdep_sim', 'fake_pr2'))], name=name)
    assert ros_probe.spin_until(lambda: ros_probe.node.count_publishers(status) == 2, 60.0)
    maxce = processes.start(['jointdep', 'run', 'jointdep_ros', 'maxce_node', '--ros-args', '-p', 'crowding_wait:=2.0'],
                            name='maxce_node')
    rc, output = _ended(processes, maxce)
    assert rc == 1, output
    assert f'{CROWDED} (ROS domain {os.environ["ROS_DOMAIN_ID"]}, namespace {ros_namespace})' in output, output
    # the second fake_pr2 shows as a second server and a second joint state publisher: whichever is seen first
    assert (f'2 MoveJoints servers on {ros_namespace}/fake_pr2/move_joints' in output
            or f'2 joint state publishers on {ros_namespace}/joint_states' in output), output
    assert '--ros-args -r __ns:=/NAME' in output and 'another ROS_DOMAIN_ID' in output, output
    assert 'Traceback' not in output, output
