"""A motion whose joint states never reach cpd_node is made again, though cpd_node never leaves the graph.

maxce_node, belief_node and cpd_node against a MoveJoints server and joint-state stream in this process: the
first goal's joint jumps to its target between two joint states at rest (its motion is lost to cpd_node, as when
a stopped or overloaded cpd_node loses samples), every later goal moves smoothly. cpd_node says on
jointdep/segments/heard that it hears the joint at rest elsewhere without having counted a motion; maxce_node
must make the motion again instead of waiting out `learn_timeout` (a loaded test run once did, for 300 s).
"""

from __future__ import annotations

import re
from typing import Any

from rclpy.action import ActionServer, GoalResponse
from rclpy.task import Future
from sensor_msgs.msg import JointState

from jointdep_core.observation_log import read_observation_log
from jointdep_msgs.action import MoveJoints
from jointdep_msgs.srv import QueryLockingState
from jointdep_node.processes import find_executable
from support import ProcessGroup, RosProbe

MOVER = 'test_mover/move_joints'
PERIOD = 0.01        # [s] between two joint states
SPEED = 0.5          # [rad/s or m/s] of the smooth motions
EXIT_WAIT = 200.0    # [s] at most, for maxce_node's one step; far below its learn_timeout


def test_a_motion_lost_to_cpd_node_is_made_again_and_counted(
        processes: ProcessGroup, ros_probe: RosProbe, tmp_path: Any) -> None:
    node = ros_probe.node
    stands = {'drawer': 0.0, 'key': 0.0}
    velocity = dict.fromkeys(stands, 0.0)
    goals: list[dict[str, float]] = []
    motion: dict[str, Any] = {}          # the smooth motion in progress: target, done (a Future)

    def tick() -> None:
        if motion:
            name, target = motion['name'], motion['target']
            step = SPEED * PERIOD
            if abs(target - stands[name]) <= step:
                stands[name], velocity[name] = target, 0.0
                done = motion.pop('done')
                motion.clear()
                done.set_result(True)
            else:
                velocity[name] = SPEED if target > stands[name] else -SPEED
                stands[name] += step * (1.0 if target > stands[name] else -1.0)
        msg = JointState(name=list(stands), position=list(stands.values()), velocity=list(velocity.values()),
                         effort=[0.0] * len(stands))
        msg.header.stamp = node.get_clock().now().to_msg()
        states.publish(msg)

    async def execute(handle: Any) -> MoveJoints.Result:
        names, targets = list(handle.request.names), list(handle.request.positions)
        goals.append(dict(zip(names, targets)))
        for name, target in zip(names, targets):
            if len(goals) == 1:
                stands[name] = target              # lost: no joint state of the motion goes out
            else:
                done = Future()
                motion.update(name=name, target=target, done=done)
                await done
        handle.succeed()
        return MoveJoints.Result(outcome=MoveJoints.Result.REACHED, reached=True,
                                 achieved=[stands[name] for name in names])

    def locking_state(_request: Any, response: Any) -> Any:
        response.success, response.locked = True, False
        return response

    ActionServer(node, MoveJoints, MOVER, execute,
                 goal_callback=lambda goal: GoalResponse.ACCEPT if goal.names else GoalResponse.REJECT)
    node.create_service(QueryLockingState, 'jointdep/oracle/query', locking_state)
    states = node.create_publisher(JointState, 'joint_states', 1000)
    node.create_timer(PERIOD, tick)
    log = tmp_path / 'obs.jsonl'
    cpd = processes.start([str(find_executable('jointdep_ros', 'cpd_node')), '--ros-args',
                           '-p', 'force_mode:=effort'], name='cpd_node')
    processes.start([str(find_executable('jointdep_ros', 'belief_node')), '--ros-args', '-p', f'log:={log}'],
                    name='belief_node')
    maxce = processes.start([str(find_executable('jointdep_ros', 'maxce_node')), '--ros-args',
                             '-p', f'move_action:={MOVER}', '-p', 'max_actions:=1', '-p', 'initial_sweep:=false',
                             '-p', 'learn_timeout:=3000.0'], name='maxce_node')
    assert ros_probe.spin_until(lambda: maxce.poll() is not None, EXIT_WAIT), processes.output(maxce)
    output = processes.output(maxce)
    assert maxce.returncode == 0, output
    missed = re.search(r'cpd_node missed the motion of (\w+): it hears \1 at [-\d.e]+, not at 0 any more, and has '
                       r'not counted a motion .*; the motion is made again', output)
    assert missed is not None, output
    joint = missed.group(1)
    assert 'has left the graph' not in output, output
    # made again: back to where it started, then to its target, each counted by cpd_node
    assert [goal[joint] for goal in goals] == [goals[0][joint], 0.0, goals[0][joint]], goals
    assert re.findall(rf'motion (\d+) of {joint}\b', processes.output(cpd)) == ['1', '2'], \
        processes.output(cpd)
    assert [o.step for o in read_observation_log(log).observations] == [1]
