"""`jointdep bag play --namespace NS`: a bag's root names and /clock played under NS, apart from a root player.

Another player on the same domain id, on the root names the bags store (/chatter, /clock), stands
for a graph someone else runs there: the test's subscribers, under its namespace, hear only the bag
played into that namespace, while a subscriber on the root names hears only the other player.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path
from typing import Any

from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from jointdep_ros.bag.player import in_namespace

T0 = 1_700_000_000 * 10**9   # the test's bag starts here...
T1 = T0 + 1000 * 10**9       # ...the other player's bag 1000 s later, so a /clock stamp says whose it is
MS = 1_000_000
RELIABLE = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)


def _chatter_bag(path: Path, text: str, start: int, count: int) -> list[bytes]:
    """A bag of `count` strings `text i` on /chatter, 10 ms apart from `start`; their CDR bytes as DDS delivers them."""
    store = get_typestore(Stores.ROS2_JAZZY)
    messages = [serialize_message(String(data=f'{text} {i}')) for i in range(count)]
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:  # type: ignore[arg-type]
        connection = writer.add_connection('/chatter', 'std_msgs/msg/String', typestore=store)
        for index, data in enumerate(messages):
            writer.write(connection, start + index * 10 * MS, data)
    return [data + bytes(-len(data) % 4) for data in messages]


def _listen(probe: Any, topic: str, into: list[Any]) -> None:
    probe.node.create_subscription(String, topic, lambda data: into.append(data), RELIABLE, raw=True)


def _clock(probe: Any, topic: str, into: list[int]) -> None:
    probe.node.create_subscription(Clock, topic, lambda m: into.append(m.clock.sec * 10**9 + m.clock.nanosec),
                                   RELIABLE)


def test_a_bag_played_under_the_namespace_is_heard_there_and_a_root_player_is_not(
        processes: Any, ros_probe: Any, ros_namespace: str, tmp_path: Path) -> None:
    ours = _chatter_bag(tmp_path / 'ours', 'ours', T0, 20)
    theirs = _chatter_bag(tmp_path / 'theirs', 'theirs', T1, 5)
    heard: list[bytes] = []                      # chatter, /clock of the test's namespace
    heard_clock: list[int] = []
    root: list[bytes] = []                       # /chatter, /clock: the other player's names
    root_clock: list[int] = []
    _listen(ros_probe, 'chatter', heard)
    _clock(ros_probe, 'clock', heard_clock)
    _listen(ros_probe, '/chatter', root)
    _clock(ros_probe, '/clock', root_clock)

    # ROS_NAMESPACE (set for the test) is not read by bag play: without --namespace it plays the names stored
    other = processes.start(['jointdep', 'bag', 'play', str(tmp_path / 'theirs'), '--loop', '--clock', '50',
                             '--wait-subscribers', '15'], name='root_player')
    assert ros_probe.spin_until(lambda: len(root) >= len(theirs) and root_clock, 30.0), processes.output(other)

    player = processes.start(['jointdep', 'bag', 'play', str(tmp_path / 'ours'), '--loop', '--clock', '50',
                              '--namespace', ros_namespace, '--wait-subscribers', '15'], name='player')
    assert ros_probe.spin_until(lambda: len(heard) >= len(ours) and heard_clock, 30.0), \
        processes.output(player) + processes.output(other)
    during = len(root)                           # the other player still plays while ours does
    assert ros_probe.spin_until(lambda: len(root) > during, 30.0), processes.output(other)
    assert processes.stop(player) == 0, processes.output(player)
    assert processes.stop(other) == 0, processes.output(other)

    assert f'in namespace {ros_namespace}' in processes.output(player)
    assert heard[:len(ours)] == ours             # the first pass complete and in order, then passes again
    assert set(heard) <= set(ours) and set(root) <= set(theirs), (set(heard) - set(ours), set(root) - set(theirs))
    assert all(T0 <= stamp <= T0 + 190 * MS for stamp in heard_clock), heard_clock
    assert all(T1 <= stamp <= T1 + 40 * MS for stamp in root_clock), root_clock


def _jointdep(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(['jointdep', *args], capture_output=True, text=True, timeout=60, env=dict(os.environ))


def test_a_bad_namespace_or_remap_target_is_refused_naming_it(ros_env: dict[str, str], tmp_path: Path) -> None:
    _chatter_bag(tmp_path / 'bag', 'x', T0, 2)
    bad = _jointdep('bag', 'play', str(tmp_path / 'bag'), '--namespace', 'bad ns!')
    assert bad.returncode == 2 and 'Traceback' not in bad.stderr, bad.stderr
    assert "argument --namespace: 'bad ns!' is not a ROS namespace: namespace must not contain characters" \
        in bad.stderr
    target = _jointdep('bag', 'play', str(tmp_path / 'bag'), '--namespace', ros_env['ROS_NAMESPACE'],
                       '--remap', '/chatter:=bad name')
    assert target.returncode == 1 and 'Traceback' not in target.stderr, target.stderr
    assert (f"jointdep bag play: play: topic /chatter cannot be played on '{ros_env['ROS_NAMESPACE']}/bad name': "
            'topic name must not contain characters') in target.stderr
    assert 'played' not in target.stdout


def test_the_namespace_goes_before_every_name_absolute_or_relative() -> None:
    assert in_namespace('/cabinet1', '/chatter') == '/cabinet1/chatter'
    assert in_namespace('cabinet1/', 'AAA') == '/cabinet1/AAA'
    assert in_namespace('/a/b', '/ft/r_gripper_motor') == '/a/b/ft/r_gripper_motor'
    assert in_namespace('', 'AAA') == '/AAA' and in_namespace('/', '/clock') == '/clock'
