"""Benchmark: CPU proprioception_node and `jointdep bag record` spend on the PR2's high-rate streams (no asserts).

A publisher in this process plays a PR2 at rest: its URDF, /joint_states of its 30 movable joints at
100 Hz and the wrist wrench /ft/r_gripper_motor at 1 kHz, stamped exactly 10 ms and 1 ms apart, for
`--seconds` of wall time. proprioception_node (pr2_cabinet) turns every state into a furniture state;
`jointdep bag record` records both streams. Printed per run: each process's CPU (user + system)
from the moment it is subscribed and idle to the moment it has handled every message (the recorder:
until it has closed its bag), so CPU, not wall time, which another process's load does not change
much. Run:

    python tests/bench/bench_high_rate_streams.py [--seconds 20] [--runs 3]
"""

from __future__ import annotations

import argparse
import os
import random
import re
import resource
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

os.environ.setdefault('ROS_DOMAIN_ID', str(random.SystemRandom().randint(1, 100)))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))       # tests/: the PR2 the tests play

import rclpy  # noqa: E402  (the ROS environment above must be set first)
from ament_index_python.packages import get_package_prefix  # noqa: E402
from geometry_msgs.msg import WrenchStamped  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from jointdep_node.qos import JOINT_STATE_DEPTH, WRENCH_DEPTH, sensor_qos  # noqa: E402
from jointdep_ros.proprioception_node import description_qos  # noqa: E402
from pr2_robot import URDF, good_robot  # noqa: E402

STATES, WRENCH, FELT = '/joint_states', '/ft/r_gripper_motor', '/furniture/joint_states'
WAIT = 60.0              # [s] the longest wait for a process to start or to catch up


def cpu_seconds(pid: int) -> float:
    """User + system CPU [s] process `pid` has used so far."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


class Pr2Streams:
    """The PR2's URDF, joint states and wrench, published from `node`, stamped from 100 s on."""

    def __init__(self, node: Node) -> None:
        self.description = node.create_publisher(String, 'robot_description', description_qos())
        self.states = node.create_publisher(JointState, STATES, sensor_qos(JOINT_STATE_DEPTH))
        self.wrench = node.create_publisher(WrenchStamped, WRENCH, sensor_qos(WRENCH_DEPTH))
        robot = good_robot()
        self.state = JointState(name=list(robot), position=list(robot.values()), velocity=[0.0] * len(robot),
                                effort=[0.0] * len(robot))
        self.sample = WrenchStamped()
        self.sample.header.frame_id = 'r_wrist_roll_link'
        self.ms = 100_000                    # the next wrench sample's stamp [ms]
        self.published = 0                   # joint states

    @property
    def sent(self) -> int:
        """Joint states and wrench samples published so far."""
        return self.published + self.ms - 100_000

    def publish_until(self, ms: int) -> None:
        """Every wrench sample stamped before `ms` [ms], and a joint state on every 10 ms."""
        while self.ms < ms:
            if self.ms % 10 == 0:
                self.state.header.stamp.sec, nanosec = divmod(self.ms, 1000)
                self.state.header.stamp.nanosec = nanosec * 1_000_000
                self.states.publish(self.state)
                self.published += 1
            self.sample.header.stamp.sec, nanosec = divmod(self.ms, 1000)
            self.sample.header.stamp.nanosec = nanosec * 1_000_000 + 500_000
            self.wrench.publish(self.sample)
            self.ms += 1


def _wait(executor: SingleThreadedExecutor, done: Callable[[], bool], what: str) -> None:
    """Spin until `done()`; SystemExit saying `what` did not happen after WAIT seconds."""
    deadline = time.monotonic() + WAIT
    while not done():
        if time.monotonic() > deadline:
            raise SystemExit(f'bench: {what} within {WAIT:g} s')
        executor.spin_once(timeout_sec=0.01)


def run(seconds: float) -> tuple[float, float, int, int]:
    """One run: CPU [s] of proprioception_node and of the recorder, the messages it wrote and those published."""
    env = dict(os.environ)
    node_exe = Path(get_package_prefix('jointdep_ros')) / 'lib' / 'jointdep_ros' / 'proprioception_node'
    felt_node = subprocess.Popen([str(node_exe), '--ros-args', '-p', 'world:=pr2_cabinet'], env=env,
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    bag = Path(tempfile.mkdtemp(prefix='bench_high_rate_')) / 'bag'
    recorder = subprocess.Popen(['jointdep', 'bag', 'record', str(bag), '--topics', STATES, WRENCH], env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, start_new_session=True)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('bench_high_rate_streams', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    felt = [0]
    node.create_subscription(JointState, FELT, lambda _msg: felt.__setitem__(0, felt[0] + 1),
                             sensor_qos(JOINT_STATE_DEPTH))
    streams = Pr2Streams(node)
    try:
        _wait(executor, lambda: (streams.states.get_subscription_count() >= 2
                                 and streams.wrench.get_subscription_count() >= 2
                                 and streams.description.get_subscription_count() >= 1),
              'proprioception_node and the recorder did not subscribe')
        streams.description.publish(String(data=URDF))

        def calibrated() -> bool:
            streams.publish_until(streams.ms + 10)
            return felt[0] > 0

        _wait(executor, calibrated, 'proprioception_node published no furniture state')
        settled = time.monotonic() + 1.0
        while time.monotonic() < settled:
            executor.spin_once(timeout_sec=0.05)
        unfelt = streams.published - felt[0]        # the states that came before the URDF
        start = cpu_seconds(felt_node.pid), cpu_seconds(recorder.pid)
        first, t0 = streams.ms, time.monotonic()
        while (elapsed := time.monotonic() - t0) < seconds:
            streams.publish_until(first + int(elapsed * 1000))
            executor.spin_once(timeout_sec=0.001)
        streams.publish_until(streams.ms + 10)
        _wait(executor, lambda: streams.published - felt[0] == unfelt, 'proprioception_node did not catch up')
        felt_cpu = cpu_seconds(felt_node.pid) - start[0]
        children = resource.getrusage(resource.RUSAGE_CHILDREN)
        os.killpg(recorder.pid, signal.SIGINT)
        out, _ = recorder.communicate(timeout=WAIT)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        recorder_cpu = after.ru_utime + after.ru_stime - children.ru_utime - children.ru_stime - start[1]
        written = re.search(r'wrote .*: (\d+) messages', out)
        return felt_cpu, recorder_cpu, int(written.group(1)) if written else -1, streams.sent
    finally:
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
        for process in (felt_node, recorder):
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGINT)
                process.wait(WAIT)


def main() -> int:
    """Print every run's figures, then the median of the runs."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=20.0, help='wall seconds of publishing per run')
    parser.add_argument('--runs', type=int, default=3)
    args = parser.parse_args()
    results = []
    for index in range(args.runs):
        felt_cpu, recorder_cpu, written, sent = run(args.seconds)
        results.append((felt_cpu, recorder_cpu))
        print(f'run {index + 1}: proprioception_node {felt_cpu:6.2f} s CPU, recorder {recorder_cpu:6.2f} s CPU '
              f'({written} of {sent} messages written) for {args.seconds:g} s of 100 Hz states and 1 kHz wrench',
              flush=True)
    for name, values in (('proprioception_node', [r[0] for r in results]), ('recorder', [r[1] for r in results])):
        print(f'{name:20s} median {statistics.median(values):6.2f} s CPU')
    return 0


if __name__ == '__main__':
    sys.exit(main())
