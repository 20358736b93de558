"""Benchmark: a key turn cancelled at once, then the next turn, with the whole simulated PR2 (arm_mover).

Each cycle (every other one first pushes the open drawer against its lock, as test_pr2_whole_robot
does): key to 2.5 rad, key to 2.0 rad cancelled as soon as it is accepted, key to 1.45 rad. The
turn after the cancelled one must reach 1.45 rad: planned from a robot state taken before the
cancelled turn moved the arm, fake_pr2's controller aborts it at once. Printed: how many next turns
failed, how many cancelled turns were under way when stopped, the age of the robot and felt joint
states when they reached this host (felt ones: how far proprioception_node runs behind the robot)
and arm_mover's CPU. Load-dependent
figures, so printed here, never asserted. Run:

    python tests/bench/bench_arm_mover_cancel.py [--cycles 20]
"""

from __future__ import annotations

import argparse
import os
import random
import tempfile
import time
from pathlib import Path
from typing import Any

import rclpy
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState

from jointdep_msgs.action import MoveJoints
from jointdep_node.processes import ProcessGroup
from jointdep_node.qos import sensor_qos

RESULT = MoveJoints.Result
WAIT = 120.0        # s: most a goal or its result may take before the cycle is called failed
TICKS = os.sysconf('SC_CLK_TCK')


def _cpu_seconds(pid: int) -> float:
    """User + system CPU [s] a process has used."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


class _Client:
    """MoveJoints goals to arm_mover, and the age of the joint states this process receives."""

    def __init__(self) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('bench_arm_mover_cancel', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.client = ActionClient(self.node, MoveJoints, '/arm_mover/move_joints')
        self.ages: dict[str, list[float]] = {'/joint_states': [], '/furniture/joint_states': []}
        for topic in self.ages:
            self.node.create_subscription(JointState, topic, lambda m, i, t=topic: self._age(t, m, i),
                                          sensor_qos(1000))

    def _age(self, topic: str, message: JointState, info: dict[str, int]) -> None:
        """How old the state was when it reached this host (its stamp against the DDS reception time)."""
        stamp = message.header.stamp.sec + 1e-9 * message.header.stamp.nanosec
        self.ages[topic].append(1e-9 * info['received_timestamp'] - stamp)

    def wait(self, future: Any, timeout: float = WAIT) -> Any:
        self.executor.spin_until_future_complete(future, timeout_sec=timeout)
        if not future.done():
            raise TimeoutError(f'no answer from arm_mover within {timeout:g} s')
        return future.result()

    def send(self, joint: str, position: float) -> Any:
        handle = self.wait(self.client.send_goal_async(MoveJoints.Goal(names=[joint], positions=[position])))
        if not handle.accepted:
            raise RuntimeError(f'goal {joint} -> {position} not accepted')
        return handle

    def move(self, joint: str, position: float) -> Any:
        return self.wait(self.send(joint, position).get_result_async()).result

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def run(cycles: int) -> dict[str, float]:
    """Run the cycles against a fresh fake_pr2, proprioception_node and arm_mover; the figures."""
    os.environ.update(ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                      ROS_DOMAIN_ID=os.environ.get('ROS_DOMAIN_ID', str(random.SystemRandom().randint(1, 100))))
    with tempfile.TemporaryDirectory() as logs:
        group = ProcessGroup(Path(logs))
        client: _Client | None = None
        try:
            group.start_node('jointdep_sim', 'fake_pr2', {'world': 'pr2_cabinet', 'robot': 'pr2', 'rate': 1.0})
            group.start_node('jointdep_ros', 'proprioception_node', {'world': 'pr2_cabinet'})
            mover = group.start_node('jointdep_ros', 'arm_mover', {'world': 'pr2_cabinet'})
            client = _Client()
            if not client.client.wait_for_server(timeout_sec=WAIT):
                raise TimeoutError('arm_mover/move_joints not served')
            first = client.move('key', 2.5)          # arm_mover holds it until it has seen the robot
            if first.outcome != RESULT.REACHED:
                raise RuntimeError(f'the first turn did not reach 2.5 rad: {first.message}')
            cpu, failed, under_way = _cpu_seconds(mover.process.pid), 0, 0
            begin = time.monotonic()
            for cycle in range(cycles):
                if cycle % 2 == 0:
                    for joint, position in (('key', 1.45), ('drawer', 0.25), ('key', 2.5), ('drawer', 0.0)):
                        client.move(joint, position)
                else:
                    client.move('key', 2.5)
                cancelled = client.send('key', 2.0)
                client.wait(cancelled.cancel_goal_async())
                after = client.move('key', 1.45)
                stopped = client.wait(cancelled.get_result_async()).result.achieved[0]
                under_way += abs(stopped - 2.5) > 0.01
                failed += after.outcome != RESULT.REACHED
                if cycle % 2 == 0:
                    client.move('drawer', 0.0)
            wall = time.monotonic() - begin
            robot, felt = (sorted(client.ages[topic]) for topic in ('/joint_states', '/furniture/joint_states'))
            return {'cycles': cycles, 'failed': failed, 'cancelled under way': under_way,
                    'wall per cycle [s]': wall / cycles,
                    'arm_mover CPU [% of a core]': 100.0 * (_cpu_seconds(mover.process.pid) - cpu) / wall,
                    'robot state age p90 [s]': robot[int(0.9 * len(robot))], 'robot state age max [s]': robot[-1],
                    'felt state age p90 [s]': felt[int(0.9 * len(felt))], 'felt state age max [s]': felt[-1]}
        finally:
            if client is not None:
                client.close()
            group.stop_all()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--cycles', type=int, default=20)
    for name, value in run(parser.parse_args().cycles).items():
        print(f'{name}: {value:.3f}' if isinstance(value, float) else f'{name}: {value}')


if __name__ == '__main__':
    main()
