"""Bags written by other tools or damaged: info, old sqlite3 formats, truncation, missing pieces, settings.

The bags store root names (/chatter, /latched); they are played under the test's namespace
(`--namespace`), where the probe subscribes by relative name, so no other graph on the domain hears
them or is heard.
"""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from jointdep_ros.bag import BagError, BagPlayer, BagReader, BagRecorder, format_summary, parse_remap, summarize
from jointdep_ros.bag.qos import parse_offered_qos, playback_profile

T0 = 1_700_000_000 * 10**9
INFINITE = QosTime(9223372036, 854775807)
RELIABLE = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _qos(durability: QosDurability, reliability: QosReliability = QosReliability.RELIABLE) -> Qos:
    return Qos(QosHistory.UNKNOWN, 0, reliability, durability, INFINITE, INFINITE, QosLiveliness.AUTOMATIC,
               INFINITE, False)


def _string(text: str) -> bytes:
    return serialize_message(String(data=text))


def _write(path: Path, messages: list[tuple[str, str, int, bytes]], *, storage: StoragePlugin = StoragePlugin.MCAP,
           version: int = 9, latched: tuple[str, ...] = (), zstd: bool = False) -> None:
    """A bag written by rosbags itself (the way other tools write them): (topic, type, stamp, data) each."""
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg('string name\nint32 id', 'foo_msgs/msg/Bar'))
    writer = Writer(path, version=version, storage_plugin=storage)  # type: ignore[arg-type]
    if zstd:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    with writer:
        connections: dict[str, Any] = {}
        for topic, msgtype, stamp, data in messages:
            if topic not in connections:
                durability = QosDurability.TRANSIENT_LOCAL if topic in latched else QosDurability.VOLATILE
                connections[topic] = writer.add_connection(topic, msgtype, typestore=store,
                                                           offered_qos_profiles=[_qos(durability)])
            writer.write(connections[topic], stamp, data)


def _chatter(count: int, period_ns: int = 10_000_000, size: int = 0) -> list[tuple[str, str, int, bytes]]:
    """Strings on /chatter; `size` random hex digits each (so compression cannot shrink them away)."""
    rng = np.random.default_rng(0)
    return [('/chatter', 'std_msgs/msg/String', T0 + i * period_ns,
             _string(f'{i}:' + ''.join('0123456789abcdef'[d] for d in rng.integers(0, 16, size))))
            for i in range(count)]


def _jointdep(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(['jointdep', *args], capture_output=True, text=True, timeout=60, env=dict(os.environ))


def _collect(probe: Any, subscriptions: dict[str, Any]) -> list[tuple[str, bytes]]:
    """The probe subscribed raw (topic relative to its namespace -> (class, QoS)); (topic, bytes) as they arrive."""
    received: list[tuple[str, bytes]] = []
    for topic, (cls, qos) in subscriptions.items():
        probe.node.create_subscription(cls, topic, lambda data, t=topic: received.append((t, data)), qos, raw=True)
    return received


def _play(processes: Any, probe: Any, args: list[str], received: list[Any]) -> tuple[int, str]:
    """Run `jointdep bag play` in the probe's namespace until it exits, then wait until `received` holds every
    message it says it played.

    The player waits for the reliable subscribers' acknowledgements before it exits, so what it
    played is on its way here; nothing is waited for by the clock.
    """
    player = processes.start(['jointdep', 'bag', 'play', *args, '--namespace', probe.namespace,
                              '--wait-subscribers', '15'], name='play')
    assert probe.spin_until(lambda: player.poll() is not None, 60.0), processes.output(player)
    output = processes.output(player)
    played = re.search(r'played (?:the )?(\d+) messages', output)
    assert played is not None, output
    assert probe.spin_until(lambda: len(received) >= int(played.group(1)), 20.0), (len(received), output)
    return player.returncode, output


class SimulatedTime:
    """A monotonic clock that moves only when the player sleeps (or a test callback advances it)."""

    def __init__(self) -> None:
        self.now = 1000.0

    def monotonic(self) -> float:
        """The current simulated instant (s)."""
        return self.now

    def sleep(self, seconds: float) -> None:
        """Advance the clock instead of waiting."""
        self.now += max(0.0, seconds)


def test_info_reports_duration_counts_rates_types_and_qos(ros_env: dict[str, str], tmp_path: Path) -> None:
    bag = tmp_path / 'info'
    messages = [('/a', 'std_msgs/msg/String', T0 + i * 100_000_000, _string(str(i))) for i in range(11)]
    messages += [('/b', 'std_msgs/msg/String', T0 + ns, _string('b')) for ns in (200_000_000, 600_000_000,
                                                                                    1_000_000_000)]
    _write(bag, sorted(messages, key=lambda m: m[2]), latched=('/b',))
    summary = summarize(bag)
    assert summary.version == 9 and summary.storage == 'mcap' and summary.message_count == 14
    assert summary.duration == pytest.approx(1.0) and summary.start_ns == T0
    a, b = summary.topics
    assert (a.name, a.msgtype, a.count, b.count) == ('/a', 'std_msgs/msg/String', 11, 3)
    assert a.rate_hz == pytest.approx(10.0) and b.rate_hz == pytest.approx(2.5)
    assert (a.durability, b.durability, b.reliability) == ('volatile', 'transient_local', 'reliable')
    result = _jointdep('bag', 'info', str(bag))
    assert result.returncode == 0, result.stderr
    assert result.stdout == format_summary(summary) + '\n'
    assert 'Duration:          1.000000000s' in result.stdout
    assert 'Messages:          14' in result.stdout
    assert 'Topic: /a | Type: std_msgs/msg/String | Count: 11 | Rate: 10.00 Hz | QoS: reliable, volatile' \
        in result.stdout
    assert 'Topic: /b | Type: std_msgs/msg/String | Count: 3 | Rate: 2.50 Hz | QoS: reliable, transient_local' \
        in result.stdout


@pytest.mark.parametrize('zstd', [False, True], ids=['plain', 'zstd'])
def test_truncated_mcap_yields_the_messages_before_the_damage_then_reports_the_file(tmp_path: Path,
                                                                                    zstd: bool) -> None:
    bag = tmp_path / 'cut'
    messages = _chatter(60, size=50_000)  # ~3 MB: three chunks of 1 MiB
    _write(bag, messages, zstd=zstd)
    mcap = bag / 'cut.mcap'
    os.truncate(mcap, int(mcap.stat().st_size * 0.6))
    reader = BagReader(bag)
    assert reader.problem is not None and str(mcap) in str(reader.problem)
    read: list[bytes] = []
    with pytest.raises(BagError, match=rf'{mcap}: truncated'):
        for message in reader.messages():
            read.append(message.data)
    assert 0 < len(read) < len(messages)
    assert read == [data for *_, data in messages[:len(read)]]
    if not zstd:
        assert len(read) >= 30  # the partial uncompressed chunk is read up to the cut
    assert reader.topics['/chatter'].count == len(read)
    result = _jointdep('bag', 'info', str(bag))
    assert result.returncode == 1 and f'Messages:          {len(read)}' in result.stdout
    assert f'Damaged:           {mcap}: truncated' in result.stdout


def test_playing_a_truncated_bag_publishes_what_precedes_the_damage_then_fails(
        processes: Any, ros_probe: Any, tmp_path: Path) -> None:
    bag = tmp_path / 'cut'
    messages = _chatter(50)
    _write(bag, messages)
    mcap = bag / 'cut.mcap'
    os.truncate(mcap, int(mcap.stat().st_size * 0.3))  # inside the one chunk, past the channel records
    received = _collect(ros_probe, {'chatter': (String, RELIABLE)})
    code, output = _play(processes, ros_probe, [str(bag)], received)
    assert code == 1, output
    assert f'jointdep bag play: {mcap}: truncated' in output
    assert 0 < len(received) < len(messages)
    assert [data for _, data in received] == [data + bytes(-len(data) % 4) for *_, data in messages[:len(received)]]
    assert f'played the {len(received)} messages before the damage' in output


def test_missing_metadata_is_an_error_naming_the_file_and_the_storage_file_still_opens(tmp_path: Path) -> None:
    bag = tmp_path / 'nometa'
    _write(bag, _chatter(5))
    (bag / 'metadata.yaml').unlink()
    with pytest.raises(BagError, match=rf'{bag}/metadata.yaml: metadata.yaml is missing.*nometa.mcap'):
        BagReader(bag)
    result = _jointdep('bag', 'play', str(bag))
    assert result.returncode == 1 and f'{bag}/metadata.yaml: metadata.yaml is missing' in result.stderr
    with BagReader(bag / 'nometa.mcap') as reader:
        assert reader.version is None and len(list(reader.messages())) == 5
    with pytest.raises(BagError, match=rf'{tmp_path}/absent: no such bag'):
        BagReader(tmp_path / 'absent')


def test_unknown_message_type_is_an_error_naming_bag_topic_and_type(ros_probe: Any, tmp_path: Path) -> None:
    bag = tmp_path / 'unknown'
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg('string name\nint32 id', 'foo_msgs/msg/Bar'))
    bar = store.types['foo_msgs/msg/Bar'](name='x', id=3)
    _write(bag, [('/bar', 'foo_msgs/msg/Bar', T0, bytes(store.serialize_cdr(bar, 'foo_msgs/msg/Bar'))),
                 *_chatter(2)])
    result = _jointdep('bag', 'play', str(bag))
    assert result.returncode == 1
    assert f"{bag}: topic /bar: message type 'foo_msgs/msg/Bar' is not installed here" in result.stderr
    player = BagPlayer(ros_probe.node, bag, topics=['/chatter'], namespace=ros_probe.namespace)  # the others play
    assert list(player.publishers) == ['/chatter']
    assert player.outputs == {'/chatter': f'{ros_probe.namespace}/chatter'}
    player.close()


@pytest.mark.parametrize('version', [8, 5])
def test_sqlite3_bag_in_older_metadata_versions_plays_with_recorded_qos(
        processes: Any, ros_probe: Any, tmp_path: Path, version: int) -> None:
    bag = tmp_path / f'old{version}'
    messages = _chatter(20) + [('/latched', 'std_msgs/msg/String', T0 + 300_000_000, _string('state'))]
    _write(bag, messages, storage=StoragePlugin.SQLITE3, version=8, latched=('/latched',))
    if version == 5:  # what Humble's `ros2 bag record` wrote: no ros_distro, no type hashes, no custom data
        metapath = bag / 'metadata.yaml'
        metadata = yaml.safe_load(metapath.read_text())
        info = metadata['rosbag2_bagfile_information']
        info['version'] = 5
        for key in ('ros_distro', 'custom_data'):
            info.pop(key, None)
        for topic in info['topics_with_message_count']:
            topic['topic_metadata'].pop('type_description_hash')
        metapath.write_text(yaml.safe_dump(metadata))
    assert BagReader(bag).version == version
    received = _collect(ros_probe, {'chatter': (String, RELIABLE), 'latched': (String, LATCHED)})
    code, output = _play(processes, ros_probe, [str(bag)], received)
    assert code == 0, output
    assert sorted(received) == sorted((t.lstrip('/'), d + bytes(-len(d) % 4)) for t, _, _, d in messages)
    assert [d for t, d in received if t == 'chatter'] == [d + bytes(-len(d) % 4) for *_, d in messages[:20]]


def test_player_offers_recorded_qos_and_honours_topics_remaps_offset_and_clock(
        processes: Any, ros_probe: Any, tmp_path: Path) -> None:
    bag = tmp_path / 'select'
    messages = _chatter(20, period_ns=50_000_000) + [('/latched', 'std_msgs/msg/String', T0, _string('s'))]
    _write(bag, sorted(messages, key=lambda m: m[2]), latched=('/latched',))
    received = _collect(ros_probe, {'renamed': (String, RELIABLE), 'latched': (String, LATCHED)})
    clock: list[int] = []  # the remapped topic and /clock are played under the namespace too
    ros_probe.node.create_subscription(Clock, 'clock', lambda m: clock.append(m.clock.sec * 10**9 + m.clock.nanosec),
                                       QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT))
    code, output = _play(processes, ros_probe, [str(bag), '--topics', '/chatter', '--remap', '/chatter:=/renamed',
                                                '--start-offset', '0.5', '--clock', '100'], received)
    assert code == 0, output
    assert [d for _, d in received] == [d + bytes(-len(d) % 4) for *_, d in messages[10:20]]
    assert {t for t, _ in received} == {'renamed'}
    # /clock is best effort here, so which ticks arrive is not asserted; the schedule is, below
    assert clock and clock == sorted(clock) and T0 + 500_000_000 <= clock[0] and clock[-1] <= T0 + 950_000_000


def test_clock_ticks_at_its_rate_in_bag_time_and_once_per_message(ros_probe: Any, tmp_path: Path) -> None:
    bag = tmp_path / 'ticks'
    messages = _chatter(20, period_ns=50_000_000)
    _write(bag, messages)
    time = SimulatedTime()
    ticks: list[int] = []
    played: list[tuple[int, float]] = []
    player = BagPlayer(ros_probe.node, bag, namespace=ros_probe.namespace, start_offset=0.5, clock_hz=100.0,
                       rate=2.0, now=time.monotonic, sleep=time.sleep)
    try:
        stats = player.play(on_clock=ticks.append, on_message=lambda m: played.append((m.timestamp, time.now)))
    finally:
        player.close()
    assert stats.published == 10 and stats.max_lateness == pytest.approx(0.0, abs=1e-9)
    # 100 Hz of wall time at rate 2 is a tick every 20 ms of bag time; the messages (50 ms apart) carry their own
    assert ticks == sorted(set(ticks))
    expected = sorted({T0 + 500_000_000 + k * 20_000_000 for k in range(23)} | {s for s, _ in played})
    assert ticks == expected
    assert [s for s, _ in played] == [s for _, _, s, _ in messages[10:]]
    assert [t - played[0][1] for _, t in played] == pytest.approx([0.025 * i for i in range(10)], abs=1e-9)


def test_loop_plays_the_bag_again_until_interrupted(processes: Any, ros_probe: Any, tmp_path: Path) -> None:
    bag = tmp_path / 'loop'
    messages = _chatter(5, period_ns=20_000_000)
    _write(bag, messages)
    received = _collect(ros_probe, {'chatter': (String, RELIABLE)})
    player = processes.start(['jointdep', 'bag', 'play', str(bag), '--loop', '--namespace', ros_probe.namespace,
                              '--wait-subscribers', '15'], name='loop')
    assert ros_probe.spin_until(lambda: len(received) >= 12, 30.0), processes.output(player)
    assert processes.stop(player) == 0
    once = [d + bytes(-len(d) % 4) for *_, d in messages]
    assert [d for _, d in received[:10]] == once + once
    assert 'pass(es)' in processes.output(player) and '(stopped)' in processes.output(player)


def test_corrupt_sqlite3_bag_is_an_error_naming_the_database(tmp_path: Path) -> None:
    bag = tmp_path / 'corrupt'
    _write(bag, _chatter(200), storage=StoragePlugin.SQLITE3)
    database = bag / 'corrupt.db3'
    data = bytearray(database.read_bytes())
    data[100:len(data) - 100] = bytes(len(data) - 200)
    database.write_bytes(bytes(data))
    with pytest.raises(BagError, match=rf'{bag}: cannot read the bag: .*{database}'):
        BagReader(bag)


def test_bad_settings_are_rejected_with_the_value(ros_probe: Any, tmp_path: Path) -> None:
    bag = tmp_path / 'ok'
    _write(bag, _chatter(3))
    node = ros_probe.node
    with pytest.raises(BagError, match='rate must be a positive number, got 0'):
        BagPlayer(node, bag, rate=0.0)
    with pytest.raises(BagError, match='start_offset must be >= 0 s, got -1'):
        BagPlayer(node, bag, start_offset=-1.0)
    with pytest.raises(BagError, match=r'topics: /nope not in the bag; it has /chatter'):
        BagPlayer(node, bag, topics=['/nope'])
    with pytest.raises(BagError, match=r'remaps: /other not in the bag'):
        BagPlayer(node, bag, remaps={'/other': '/x'})
    with pytest.raises(BagError, match="remap '/a=/b': expected FROM:=TO"):
        parse_remap('/a=/b')
    assert parse_remap('/a:=/b') == ('/a', '/b')
    with pytest.raises(BagError, match='either topics or all_topics'):
        BagRecorder(node, tmp_path / 'new', topics=['/a'], all_topics=True)
    with pytest.raises(BagError, match=rf'{bag}: cannot create the bag: .*exists'):
        BagRecorder(node, bag, all_topics=True)
    result = _jointdep('bag', 'record', str(tmp_path / 'x'), '--all', '--duration', '0')
    assert result.returncode == 1 and 'record: --duration must be > 0 s, got 0.0' in result.stderr


def test_offered_qos_text_of_every_metadata_version_parses_and_adapts_like_ros2_bag() -> None:
    v9 = yaml.safe_dump([{'history': 'keep_last', 'depth': 5, 'reliability': 'best_effort',
                          'durability': 'transient_local', 'deadline': {'sec': 1, 'nsec': 2},
                          'lifespan': {'sec': 0, 'nsec': 0}, 'liveliness': 'automatic',
                          'liveliness_lease_duration': {'sec': 0, 'nsec': 0},
                          'avoid_ros_namespace_conventions': False}])
    v8 = v9.replace('keep_last', '1').replace('best_effort', '2').replace('transient_local', '1') \
        .replace('automatic', '1')
    for text in (v9, v8):
        (qos,) = parse_offered_qos(text)
        assert (qos.history, qos.depth, qos.reliability, qos.durability, qos.deadline) == (
            QosHistory.KEEP_LAST, 5, QosReliability.BEST_EFFORT, QosDurability.TRANSIENT_LOCAL, QosTime(1, 2))
    assert parse_offered_qos('') == []
    with pytest.raises(BagError, match="durability: unknown value 'sometimes'"):
        parse_offered_qos(v9.replace('transient_local', 'sometimes'))
    with pytest.raises(BagError, match='expected a list of profiles'):
        parse_offered_qos('history: 1')
    latched, volatile = _qos(QosDurability.TRANSIENT_LOCAL), _qos(QosDurability.VOLATILE)
    assert playback_profile([latched, latched]).durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert playback_profile([latched, volatile]).durability == DurabilityPolicy.VOLATILE  # disagreement
    assert playback_profile([_qos(QosDurability.VOLATILE, QosReliability.BEST_EFFORT)]).reliability == \
        ReliabilityPolicy.BEST_EFFORT
    assert playback_profile([]).reliability == ReliabilityPolicy.RELIABLE
    assert playback_profile([latched]).depth == 10                 # what a late joiner gets: as recorded
    assert playback_profile([volatile]).depth == 1000              # reliable delivery of a burst
