"""The paper's real experiment with the whole simulated PR2: MaxCE learns drawer <- key from proprioception alone.

The graph is the one `jointdep explore --robot pr2` starts: fake_pr2 robot:=pr2, proprioception_node,
arm_mover, cpd_node on the felt furniture states (force_mode effort), belief_node, oracle_node (sim)
and maxce_node moving through arm_mover. No node of it reads the simulator's ground-truth topic.

Not part of `make test`: over DDS it reached its target in 1 of 4 runs on a loaded machine (see the
README). Run it with `python -m pytest tests/bench/bench_explore_pr2_whole_robot.py`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from ament_index_python.packages import get_package_prefix

from jointdep_msgs.msg import DependencyBelief
from jointdep_node.qos import BELIEF_HISTORY, state_qos
from support import ProcessGroup, RosProbe

TRUTH = '/ground_truth/furniture_joint_states'
ACTIONS = 8


def _exe(package: str, name: str) -> list[str]:
    return [str(Path(get_package_prefix(package)) / 'lib' / package / name), '--ros-args']


def _params(**values: Any) -> list[str]:
    args = []
    for name, value in values.items():
        text = ('true' if value else 'false') if isinstance(value, bool) else str(value)
        args += ['-p', f'{name}:={text}']
    return args


def pr2_graph(processes: ProcessGroup, log: Path, actions: int) -> Any:
    """Start the whole-robot graph; returns maxce_node's process."""
    sim_time = {'use_sim_time': True}
    processes.start(_exe('jointdep_sim', 'fake_pr2') + _params(world='pr2_cabinet', robot='pr2', seed=3),
                    name='fake_pr2')
    processes.start(_exe('jointdep_ros', 'proprioception_node') + _params(world='pr2_cabinet'),
                    name='proprioception_node')
    processes.start(_exe('jointdep_ros', 'arm_mover') + _params(world='pr2_cabinet'), name='arm_mover')
    processes.start(_exe('jointdep_ros', 'cpd_node') + _params(
        world='pr2_cabinet', joint_states_topic='furniture/joint_states', force_mode='effort',
        wrench_topic='unused/wrench', **sim_time),      # effort mode needs no F/T: do not read 1 kHz for nothing
        name='cpd_node')
    processes.start(_exe('jointdep_ros', 'belief_node') + _params(world='pr2_cabinet', log=log, **sim_time),
                    name='belief_node')
    processes.start(_exe('jointdep_ros', 'oracle_node') + _params(backend='sim', world='pr2_cabinet', **sim_time),
                    name='oracle_node')
    return processes.start(_exe('jointdep_ros', 'maxce_node') + _params(
        world='pr2_cabinet', strategy='maxce', max_actions=actions, move_action='arm_mover/move_joints',
        joint_states_topic='furniture/joint_states', **sim_time), name='maxce_node')


def _probability(belief: DependencyBelief, joint: str, master: str) -> float:
    for entry in belief.joints:
        if entry.joint == joint:
            return float(dict(zip(entry.candidates, entry.probability)).get(master, 0.0))
    return 0.0


@pytest.mark.timeout(1800)
def test_maxce_with_the_whole_pr2_finds_the_key_locks_the_drawer(processes: ProcessGroup, ros_probe: RosProbe,
                                                                   tmp_path: Path) -> None:
    beliefs: list[DependencyBelief] = []
    ros_probe.node.create_subscription(DependencyBelief, '/jointdep/belief', beliefs.append,
                                       state_qos(BELIEF_HISTORY))
    maxce = pr2_graph(processes, tmp_path / 'observations.jsonl', ACTIONS)
    graph_nodes: set[str] = set()

    def finished() -> bool:
        graph_nodes.update(name for name, _ in ros_probe.node.get_node_names_and_namespaces())
        readers = {info.node_name for info in ros_probe.node.get_subscriptions_info_by_topic(TRUTH)}
        assert readers <= {ros_probe.node.get_name()}, readers        # nobody in the graph reads the truth
        return maxce.poll() is not None

    assert ros_probe.spin_until(finished, 1500.0), processes.output(maxce)
    assert maxce.returncode == 0, processes.output(maxce)
    assert {'fake_pr2', 'proprioception_node', 'arm_mover', 'cpd_node', 'belief_node', 'oracle_node',
            'maxce_node'} <= graph_nodes
    assert ros_probe.spin_until(lambda: beliefs and beliefs[-1].observations >= ACTIONS, 30.0)
    final = beliefs[-1]
    assert _probability(final, 'drawer', 'key') >= 0.9, final
