"""Benchmark: wall-clock rates of fake_pr2's /joint_states and /ft/r_gripper_motor as another process sees them.

Rates and latencies depend on the machine's load, so they are printed here, never asserted in a
test (the tests check the stamps, which are simulated time and exact). Run:

    python tests/bench/bench_topic_rates.py [--seconds 5] [--world pr2_cabinet]
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import rclpy
from ament_index_python.packages import get_package_prefix
from geometry_msgs.msg import WrenchStamped
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState


def measure(seconds: float, world: str) -> dict[str, float]:
    """Messages per wall second on each stream over `seconds`, after both streams have started."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               ROS_DOMAIN_ID=os.environ.get('ROS_DOMAIN_ID', str(random.SystemRandom().randint(1, 100))))
    os.environ.update(env)
    executable = Path(get_package_prefix('jointdep_sim')) / 'lib' / 'jointdep_sim' / 'fake_pr2'
    sim = subprocess.Popen([str(executable), '--ros-args', '-p', f'world:={world}'], env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('bench_topic_rates', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    arrivals: dict[str, list[float]] = {'/joint_states': [], '/ft/r_gripper_motor': []}
    node.create_subscription(JointState, '/joint_states', lambda _: arrivals['/joint_states'].append(
        time.monotonic()), 1000)
    node.create_subscription(WrenchStamped, '/ft/r_gripper_motor', lambda _: arrivals['/ft/r_gripper_motor'].append(
        time.monotonic()), 10000)
    try:
        deadline = time.monotonic() + 60.0
        while not all(arrivals.values()):
            if time.monotonic() > deadline:
                raise SystemExit('fake_pr2 published nothing within 60 s')
            executor.spin_once(timeout_sec=0.05)
        settle = time.monotonic() + 1.0
        while time.monotonic() < settle:
            executor.spin_once(timeout_sec=0.01)
        start = time.monotonic()
        while time.monotonic() < start + seconds:
            executor.spin_once(timeout_sec=0.01)
        stop = time.monotonic()
        return {topic: sum(start <= t < stop for t in times) / (stop - start) for topic, times in arrivals.items()}
    finally:
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
        os.killpg(sim.pid, signal.SIGINT)
        try:
            sim.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(sim.pid, signal.SIGKILL)


def main() -> int:
    """Print the measured rates next to the real PR2's nominal ones (100 Hz and 1 kHz)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=5.0)
    parser.add_argument('--world', default='pr2_cabinet')
    args = parser.parse_args()
    rates = measure(args.seconds, args.world)
    for topic, nominal in (('/joint_states', 100.0), ('/ft/r_gripper_motor', 1000.0)):
        print(f'{topic:22s} {rates[topic]:8.1f} Hz (nominal {nominal:g} Hz)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
