"""A test's graph hears only itself: a foreign graph on the same domain id, in the root namespace, never answers it.

Someone's own exploration (default names, /jointdep/..., /fake_pr2/...) may run on the domain id a
test claimed: the test's nodes, probes and `jointdep` verbs are in the test's namespace (conftest
`ros_env`), so the foreign oracle, whose world has the drawer free, is never the one that answers.
"""

from __future__ import annotations

from pathlib import Path

from jointdep_msgs.srv import QueryLockingState
from jointdep_node.processes import find_executable
from support import ProcessGroup, RosProbe, in_namespace

FAKE_PR2 = str(find_executable('jointdep_sim', 'fake_pr2'))
ORACLE = str(find_executable('jointdep_ros', 'oracle_node'))
SERVICE = 'jointdep/oracle/query'

# pr2_cabinet's two joints without its lock: the drawer is free wherever the key is
UNLOCKED = """\
name: unlocked_cabinet
joints:
  drawer: {type: prismatic, lower: 0.0, upper: 0.35, position: [0.60, 0.00, 0.75], axis: [-1, 0, 0]}
  key: {type: revolute, lower: 0.0, upper: 3.1416, position: [0.62, 0.00, 0.80], axis: [-1, 0, 0], parent: drawer}
"""


def _oracle_query(processes: ProcessGroup, probe: RosProbe, name: str, env: dict[str, str]) -> str:
    """The last line `jointdep oracle query drawer` prints in the namespace of `env`."""
    query = processes.start(['jointdep', 'oracle', 'query', 'drawer', '--timeout', '30'], name=name, env=env)
    assert probe.spin_until(lambda: query.poll() is not None, 60.0), processes.output(query)
    return processes.output(query).strip().splitlines()[-1]


def test_a_foreign_graph_on_the_same_domain_without_namespace_does_not_answer_the_tests_graph(
        processes: ProcessGroup, ros_probe: RosProbe, ros_namespace: str, tmp_path: Path) -> None:
    foreign = {name: value for name, value in processes.env.items() if name != 'ROS_NAMESPACE'}
    world = tmp_path / 'unlocked.yaml'
    world.write_text(UNLOCKED, encoding='utf-8')
    processes.start([FAKE_PR2, '--ros-args', '-p', f'world:={world}'], name='foreign_fake_pr2', env=foreign)
    processes.start([ORACLE], name='foreign_oracle', env=foreign)
    processes.start([FAKE_PR2, '--ros-args', '-p', 'world:=pr2_cabinet'], name='fake_pr2')
    own = processes.start([ORACLE], name='oracle_node')

    # both graphs answer, each by its own world: the foreign one in the root namespace...
    assert _oracle_query(processes, ros_probe, 'foreign_query', foreign) == 'drawer: unlocked'
    # ...the test's one by the test's names: its fixtures, its probe and the verbs it runs
    assert _oracle_query(processes, ros_probe, 'query', processes.env) == 'drawer: locked'
    client = ros_probe.node.create_client(QueryLockingState, SERVICE)
    assert client.wait_for_service(timeout_sec=30.0), processes.output(own)
    ros_probe.responses_reach(client, 30.0)
    answer = ros_probe.call(client, QueryLockingState.Request(joint='drawer'), 30.0)
    assert answer.success and answer.locked, answer.message

    # once the probe has discovered the foreign oracle, it still finds one server of the name it uses
    assert ros_probe.node.resolve_service_name(SERVICE) == f'{ros_namespace}/{SERVICE}'
    assert ros_probe.spin_until(lambda: ros_probe.node.count_services(f'/{SERVICE}') == 1, 30.0)
    assert ros_probe.node.count_services(SERVICE) == 1
    both = {('oracle_node', ros_namespace), ('oracle_node', '/'), ('fake_pr2', ros_namespace), ('fake_pr2', '/')}
    assert ros_probe.spin_until(lambda: both <= set(ros_probe.node.get_node_names_and_namespaces()), 30.0)


def test_a_node_the_tests_start_takes_the_namespace_and_keeps_one_it_is_given(ros_namespace: str) -> None:
    moved = in_namespace([ORACLE], ros_namespace)
    assert moved == [ORACLE, '--ros-args', '-r', f'__ns:={ros_namespace}', '-r', f'/clock:={ros_namespace}/clock']
    given = [ORACLE, '--ros-args', '-r', f'__ns:={ros_namespace}/cabinet1']
    assert in_namespace(given, ros_namespace)[:len(given)] == given       # rcl takes the first __ns rule
    assert in_namespace(['jointdep', 'run', 'jointdep_ros', 'cpd_node'], ros_namespace)[4:6] == ['--ros-args', '-r']
    assert in_namespace(['jointdep', 'explore'], ros_namespace) == ['jointdep', 'explore']   # ROS_NAMESPACE
    assert in_namespace(['sh', '-c', 'true'], ros_namespace) == ['sh', '-c', 'true']
