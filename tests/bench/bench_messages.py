"""Benchmark of rclpy's CPU cost per JointState message on this machine (no asserts).

Why the graph tests are CPU-bound: prints the CPU one publish costs (with no subscriber, and with one
in another process) and the CPU a Python subscription costs per message taken at 1 kHz in bursts of
ten (fake_pr2 at `--rate 10`): with one message per wake-up of rclpy's SingleThreadedExecutor, with
the callback taking the rest of the queue itself, and with rclpy's EventsExecutor (which the nodes
do not use: see the README).
"""

from __future__ import annotations

import os
import random
import subprocess
import sys
import time

os.environ.setdefault('ROS_DOMAIN_ID', str(random.SystemRandom().randint(1, 100)))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

import rclpy  # noqa: E402  (the ROS environment above must be set first)
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.experimental.events_executor import EventsExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from jointdep_node.qos import JOINT_STATE_DEPTH, sensor_qos  # noqa: E402

NAMES = [f'joint{k}' for k in range(6)]
MESSAGES = 10_000
TOPIC = 'bench_messages/joint_states'


def joint_state(k: int) -> JointState:
    """A 6-joint JointState as fake_pr2 publishes it."""
    msg = JointState(name=list(NAMES), position=[0.1] * 6, velocity=[0.0] * 6, effort=[0.0] * 6)
    msg.header.stamp.sec = k
    return msg


def publish_cost(node: Node, subscribed: bool) -> float:
    """CPU per publish [s], with or without a subscriber in another process."""
    pub = node.create_publisher(JointState, TOPIC + ('_sub' if subscribed else '_none'), JOINT_STATE_DEPTH)
    reader = None
    if subscribed:
        reader = subprocess.Popen([sys.executable, __file__, 'read', pub.topic_name])
        while pub.get_subscription_count() == 0:
            time.sleep(0.05)
    start = time.process_time()
    for k in range(MESSAGES // 2):
        pub.publish(joint_state(k))
        if k % 10 == 9:
            time.sleep(0.001)
    cost = (time.process_time() - start) / (MESSAGES // 2)
    if reader is not None:
        reader.wait()
    node.destroy_publisher(pub)
    return cost


def take_cost(node: Node, drain: bool, events: bool = False) -> float:
    """CPU per message of this process's subscription [s], messages from another process at 1 kHz."""
    count = [0]

    def on_message(_msg: JointState) -> None:
        count[0] += 1
        while drain:
            with sub.handle:
                if sub.handle.take_message(sub.msg_type, sub.raw) is None:
                    return
            count[0] += 1

    topic = f'{TOPIC}_{"drain" if drain else "events" if events else "plain"}'
    sub = node.create_subscription(JointState, topic, on_message, sensor_qos(JOINT_STATE_DEPTH))
    writer = subprocess.Popen([sys.executable, __file__, 'write', node.resolve_topic_name(topic)])
    executor = EventsExecutor() if events else SingleThreadedExecutor()
    executor.add_node(node)
    while count[0] == 0:
        executor.spin_once(timeout_sec=0.1)
    start, first = time.process_time(), count[0]
    while count[0] < MESSAGES and writer.poll() is None:
        executor.spin_once(timeout_sec=0.1)
    cost = (time.process_time() - start) / max(1, count[0] - first)
    writer.wait()
    executor.remove_node(node)
    node.destroy_subscription(sub)
    return cost


def child(role: str, topic: str) -> None:
    """`read`: take MESSAGES / 2 messages (or stop after 60 s); `write`: publish MESSAGES at 1 kHz, ten per 10 ms."""
    rclpy.init()
    node = Node('bench_messages_' + role)
    if role == 'read':
        got = [0]
        node.create_subscription(JointState, topic, lambda _msg: got.__setitem__(0, got[0] + 1),
                                 sensor_qos(JOINT_STATE_DEPTH))
        deadline = time.monotonic() + 60.0
        while got[0] < MESSAGES // 2 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
        rclpy.shutdown()
        return
    pub = node.create_publisher(JointState, topic, JOINT_STATE_DEPTH)
    while pub.get_subscription_count() == 0:
        time.sleep(0.05)
    start, sent = time.monotonic(), 0
    while sent < MESSAGES + 100:
        due = min(10, int((time.monotonic() - start) * 1000) - sent)
        for _ in range(max(0, due)):
            pub.publish(joint_state(sent))
            sent += 1
        time.sleep(0.01)
    time.sleep(1.0)
    rclpy.shutdown()


def main() -> None:
    """Print the five figures in microseconds."""
    rclpy.init()
    node = Node('bench_messages')
    print(f'publish, no subscriber:          {publish_cost(node, False) * 1e6:6.0f} us CPU per message')
    print(f'publish, one subscriber:         {publish_cost(node, True) * 1e6:6.0f} us CPU per message')
    print(f'take, one per executor wake-up:  {take_cost(node, False) * 1e6:6.0f} us CPU per message')
    print(f'take, callback drains the queue: {take_cost(node, True) * 1e6:6.0f} us CPU per message')
    print(f'take, EventsExecutor:            {take_cost(node, False, events=True) * 1e6:6.0f} us CPU per message')
    node.destroy_node()
    rclpy.shutdown()


if __name__ == '__main__':
    if len(sys.argv) == 3:
        child(sys.argv[1], sys.argv[2])
    else:
        main()
