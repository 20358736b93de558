"""Benchmark of `jointdep bag play` timing: how far each message arrives from its recorded spacing (no asserts).

Writes a bag of irregular traffic on three topics (12-38 ms apart, as a busy graph publishes),
plays it with `jointdep bag play` at several rates to subscribers in this process, and prints the
error between each message's arrival (DDS receive time) and its bag time scaled by the rate.
The figure depends on the machine's load; the tests check bytes and order, never this.
"""

from __future__ import annotations

import os
import random
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

os.environ.setdefault('ROS_DOMAIN_ID', str(random.SystemRandom().randint(1, 100)))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

import rclpy  # noqa: E402  (the ROS environment above must be set first)
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime  # noqa: E402
from rosbags.rosbag2 import StoragePlugin, Writer  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402
from std_msgs.msg import String  # noqa: E402

TOPICS = ('/chatter', '/jointdep/observations', '/jointdep/belief')
T0 = 1_700_000_000 * 10**9
_INFINITE = QosTime(9223372036, 854775807)
_OFFERED = Qos(QosHistory.KEEP_LAST, 200, QosReliability.RELIABLE, QosDurability.VOLATILE, _INFINITE, _INFINITE,
               QosLiveliness.AUTOMATIC, _INFINITE, False)


def write_bag(path: Path, count: int, seed: int = 7) -> list[int]:
    """A bag of `count` strings round-robin over TOPICS, 12-38 ms apart; returns the stamps (ns)."""
    rng = np.random.default_rng(seed)
    stamps = (T0 + np.cumsum(rng.uniform(0.012, 0.038, count)) * 1e9).astype(np.int64).tolist()
    store = get_typestore(Stores.ROS2_JAZZY)
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connections = {t: writer.add_connection(t, 'std_msgs/msg/String', typestore=store,
                                                offered_qos_profiles=[_OFFERED]) for t in TOPICS}
        for index, stamp in enumerate(stamps):
            writer.write(connections[TOPICS[index % 3]], stamp, serialize_message(String(data=f'message {index}')))
    return stamps


def measure(bag: Path, stamps: list[int], rate: float) -> tuple[int, float, float, float, float]:
    """Play the bag at `rate`; (messages received, span s, timing error mean / 95th percentile / max in ms)."""
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('bench_bag_playback', context=context, enable_rosout=False)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    arrivals: list[int] = []
    profile = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)
    for topic in TOPICS:
        node.create_subscription(String, topic, lambda _data, info: arrivals.append(info['received_timestamp']),
                                 profile, raw=True)
    player = subprocess.Popen(['jointdep', 'bag', 'play', str(bag), '--rate', str(rate), '--wait-subscribers', '15'],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        while player.poll() is None:
            executor.spin_once(timeout_sec=0.01)
        output = player.stdout.read() if player.stdout is not None else ''
        played = re.search(r'played (\d+) messages', output)
        expected = int(played.group(1)) if played else len(stamps)
        deadline = time.monotonic() + 10.0
        while len(arrivals) < expected and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
    finally:
        if player.poll() is None:
            player.kill()
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
    received = np.sort(np.asarray(arrivals, dtype=np.int64))
    bag_times = (np.asarray(stamps[:len(received)], dtype=np.int64) - stamps[0]) / 1e9 / rate
    arrived = (received - received[0]) / 1e9
    error = np.abs(arrived - bag_times) * 1e3
    return len(received), float(arrived[-1]), float(error.mean()), float(np.percentile(error, 95)), float(error.max())


def main() -> None:
    """Print the figures."""
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 120
    with tempfile.TemporaryDirectory(prefix='bench-bag-') as scratch:
        bag = Path(scratch) / 'irregular'
        stamps = write_bag(bag, count)
        span = (stamps[-1] - stamps[0]) / 1e9
        print(f'bag: {count} messages on {len(TOPICS)} topics over {span:.3f} s (ROS_DOMAIN_ID '
              f'{os.environ["ROS_DOMAIN_ID"]})')
        for rate in (1.0, 2.0, 4.0):
            received, played, mean, p95, worst = measure(bag, stamps, rate)
            print(f'rate {rate:g}: {received}/{count} received over {played:.3f} s (bag {span / rate:.3f} s); '
                  f'timing error mean {mean:.3f} ms, p95 {p95:.3f} ms, max {worst:.3f} ms')


if __name__ == '__main__':
    main()
