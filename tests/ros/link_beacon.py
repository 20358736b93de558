"""A beacon across the two-host link (test_two_hosts): `send` on the robot side, `listen` on the workstation side.

`send` publishes a reliable std_msgs/Header every PERIOD seconds of wall time, frame_id the sequence
number and stamp the sender's CLOCK_MONOTONIC, and prints `sent SEQ` per message; `listen` prints
`SEQ SENT ARRIVED` per message received (its own CLOCK_MONOTONIC: both namespaces are on one machine,
so the clocks are the same). Each line is flushed, so the test can wait for a given sequence number.
"""

from __future__ import annotations

import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header

TOPIC = 'link_beacon'
PERIOD = 0.02                # [s] 50 Hz: a few kbit/s, next to the graph's traffic
QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5000, reliability=ReliabilityPolicy.RELIABLE,
                 durability=DurabilityPolicy.VOLATILE)      # 100 s of beacons: a partition loses none


def _now() -> float:
    return time.monotonic()


def main(argv: list[str]) -> int:
    """`send` or `listen` until SIGINT."""
    if argv[1:] not in (['send'], ['listen']):
        print('usage: link_beacon.py send|listen', file=sys.stderr)
        return 2
    rclpy.init()
    node = rclpy.create_node(f'link_beacon_{argv[1]}')
    if argv[1] == 'send':
        publisher = node.create_publisher(Header, TOPIC, QOS)
        sequence = [0]

        def send() -> None:
            message = Header(frame_id=str(sequence[0]))
            message.stamp.sec, message.stamp.nanosec = divmod(int(_now() * 1e9), 1_000_000_000)
            publisher.publish(message)
            print(f'sent {sequence[0]}', flush=True)
            sequence[0] += 1

        node.create_timer(PERIOD, send)
    else:
        def heard(message: Header) -> None:
            sent = message.stamp.sec + 1e-9 * message.stamp.nanosec
            print(f'{message.frame_id} {sent:.6f} {_now():.6f}', flush=True)

        node.create_subscription(Header, TOPIC, heard, QOS)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
