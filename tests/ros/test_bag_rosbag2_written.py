"""Bags as `ros2 bag record` writes them, rebuilt here: every stored message is counted, played and replayed.

Two cases from rosbag2's own test bags, made with rosbags' Writer and metadata written on purpose:
a Foxy one-file bag (metadata version 4) whose offered-QoS text differs from its storage's, as
sqlite3 and as MCAP; and a bag split into five MCAP files, topic names without the leading slash,
whose metadata starting_time lies after its first messages.
Played bags go under the test's namespace (`--namespace`), where the probe subscribes by relative name.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest
import yaml
from rcl_interfaces.msg import Log
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import CompressionFormat, CompressionMode, Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from std_msgs.msg import String

from jointdep_core.observations import Observation, append_observations
from jointdep_ros.bag import BagError, BagReader, Subject, summarize, verify
from jointdep_ros.bag.types import TypeResolver
from jointdep_ros.conversions import observation_to_msg

T0 = 1_585_866_235_112_411_371  # the start of rosbag2's Foxy talker bag
MS = 1_000_000
INFINITE = QosTime(9223372036, 854775807)
STORED_QOS = Qos(QosHistory.KEEP_LAST, 10, QosReliability.RELIABLE, QosDurability.VOLATILE, INFINITE, INFINITE,
                 QosLiveliness.AUTOMATIC, INFINITE, False)
RELIABLE = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)
SPLIT_TOPICS = ('AAA', 'BBB', 'CCC', 'DDD', 'EEE')
Message = tuple[str, str, int, bytes]  # topic, type, stamp, CDR bytes


def _foxy_qos(durability: int) -> str:
    """The offered-QoS text Foxy's recorder put in metadata.yaml (integers, zero durations)."""
    return yaml.safe_dump([{'history': 3, 'depth': 0, 'reliability': 1, 'durability': durability,
                            'deadline': {'sec': 0, 'nsec': 0}, 'lifespan': {'sec': 0, 'nsec': 0}, 'liveliness': 1,
                            'liveliness_lease_duration': {'sec': 0, 'nsec': 0},
                            'avoid_ros_namespace_conventions': False}], sort_keys=False)


def _write(path: Path, messages: list[Message], *, storage: StoragePlugin, qos: tuple[Qos, ...] = (STORED_QOS,),
           empty: tuple[tuple[str, str], ...] = (), compression: CompressionMode | None = None) -> None:
    """A bag written by rosbags (version 8): `messages` in order, `empty` topics registered without messages."""
    store = get_typestore(Stores.ROS2_JAZZY)
    resolver = TypeResolver()
    writer = Writer(path, version=8, storage_plugin=storage)  # type: ignore[arg-type]
    if compression is not None:
        writer.set_compression(compression, CompressionFormat.ZSTD)
    with writer:
        connections: dict[str, Any] = {}
        for topic, msgtype, *_ in [*messages, *((t, m, 0, b'') for t, m in empty)]:
            if topic not in connections:
                if msgtype.startswith('jointdep_msgs/'):
                    msgdef, digest = resolver.definition(msgtype)
                    connections[topic] = writer.add_connection(topic, msgtype, msgdef=msgdef, rihs01=digest,
                                                               offered_qos_profiles=list(qos))
                else:
                    connections[topic] = writer.add_connection(topic, msgtype, typestore=store,
                                                               offered_qos_profiles=list(qos))
        for topic, _, stamp, data in messages:
            writer.write(connections[topic], stamp, data)


def _v4_metadata(path: Path, files: list[str], storage: str, topics: list[dict[str, Any]], *, start: int, end: int,
                 count: int) -> None:
    """metadata.yaml as rosbag2 version 4 (Foxy) wrote it: no per-file list, QoS as text, no type hashes."""
    info = {'version': 4, 'storage_identifier': storage, 'relative_file_paths': files,
            'duration': {'nanoseconds': end - start}, 'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': count, 'topics_with_message_count': topics,
            'compression_format': '', 'compression_mode': ''}
    (path / 'metadata.yaml').write_text(yaml.safe_dump({'rosbag2_bagfile_information': info}, sort_keys=False))


def _listed(name: str, msgtype: str, count: int, qos: str) -> dict[str, Any]:
    return {'message_count': count, 'topic_metadata': {'name': name, 'type': msgtype, 'serialization_format': 'cdr',
                                                       'offered_qos_profiles': qos}}


def _talker() -> list[Message]:
    """What rosbag2's Foxy talker bag holds: 10 strings on /topic and 10 log lines on /rosout."""
    messages = []
    for i in range(10):
        messages.append(('/topic', 'std_msgs/msg/String', T0 + i * 100 * MS,
                         serialize_message(String(data=f'Hello World: {i + 1}'))))
        messages.append(('/rosout', 'rcl_interfaces/msg/Log', T0 + i * 100 * MS + MS,
                         serialize_message(Log(level=20, name='talker', msg=f"Publishing: 'Hello World: {i + 1}'"))))
    return messages


def _foxy_bag(tmp_path: Path, storage: StoragePlugin) -> tuple[Path, list[Message]]:
    """The talker bag: one storage file, version 4 metadata whose QoS text differs from the storage's."""
    bag = tmp_path / f'talker_{storage.name.lower()}'
    messages = _talker()
    _write(bag, messages, storage=storage, empty=(('/parameter_events', 'rcl_interfaces/msg/ParameterEvent'),))
    (file,) = [p.name for p in bag.iterdir() if p.suffix in ('.db3', '.mcap')]
    _v4_metadata(bag, [file], storage.name.lower(), [
        _listed('/topic', 'std_msgs/msg/String', 10, _foxy_qos(2)),
        _listed('/rosout', 'rcl_interfaces/msg/Log', 10, _foxy_qos(1)),
        _listed('/parameter_events', 'rcl_interfaces/msg/ParameterEvent', 0, _foxy_qos(2))],
        start=messages[0][2], end=messages[-1][2], count=len(messages))
    return bag, messages


def _split_bag(tmp_path: Path, *, files: int = 5, per_file: int = 24, early: int = 7) -> tuple[Path, list[Message]]:
    """Five MCAP files, 5 ms apart round-robin over AAA..EEE; the metadata starts at the message `early`."""
    bag = tmp_path / 'wbag'
    bag.mkdir()
    messages = [(SPLIT_TOPICS[i % len(SPLIT_TOPICS)], 'std_msgs/msg/String', T0 + i * 5 * MS,
                 serialize_message(String(data=f'{SPLIT_TOPICS[i % len(SPLIT_TOPICS)]} {i}')))
                for i in range(files * per_file)]
    names = []
    for index in range(files):
        part = tmp_path / f'part{index}'
        _write(part, messages[index * per_file:(index + 1) * per_file], storage=StoragePlugin.MCAP, qos=())
        names.append(f'wbag_{index}.mcap')
        shutil.move(part / f'part{index}.mcap', bag / names[-1])
    counts = {t: sum(1 for m in messages if m[0] == t) for t in SPLIT_TOPICS}
    _v4_metadata(bag, names, 'mcap', [_listed(t, 'std_msgs/msg/String', counts[t], '') for t in SPLIT_TOPICS],
                 start=messages[early][2], end=messages[-1][2], count=len(messages))
    return bag, messages


def _jointdep(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(['jointdep', *args], capture_output=True, text=True, timeout=120, env=dict(os.environ))


def _padded(data: bytes) -> bytes:
    """DDS delivers CDR payloads padded to a multiple of 4 bytes."""
    return data + bytes(-len(data) % 4)


def _play(processes: Any, probe: Any, args: list[str],
          topics: dict[str, Any]) -> tuple[int, str, list[tuple[str, bytes]]]:
    """`jointdep bag play` in the probe's namespace with raw subscribers (topic relative to it -> class); waits
    for its exit, then for all it says it played."""
    received: list[tuple[str, bytes]] = []
    for topic, cls in topics.items():
        probe.node.create_subscription(cls, topic, lambda data, t=topic: received.append((t, data)), RELIABLE,
                                       raw=True)
    player = processes.start(['jointdep', 'bag', 'play', *args, '--namespace', probe.namespace,
                              '--wait-subscribers', '15'], name='play')
    assert probe.spin_until(lambda: player.poll() is not None, 60.0), processes.output(player)
    output = processes.output(player)
    played = re.search(r'played (\d+) messages', output)
    assert played is not None, output
    assert probe.spin_until(lambda: len(received) >= int(played.group(1)), 20.0), (len(received), output)
    return player.returncode, output, received


@pytest.mark.parametrize('storage', [StoragePlugin.SQLITE3, StoragePlugin.MCAP], ids=['sqlite3', 'mcap'])
def test_foxy_bag_whose_qos_text_differs_is_read_from_its_storage(tmp_path: Path, storage: StoragePlugin) -> None:
    bag, messages = _foxy_bag(tmp_path, storage)
    with Reader(bag) as reader:  # the case of the issue: rosbags pairs nothing and reads no message
        assert reader.message_count == 20 and list(reader.messages()) == []
    with BagReader(bag) as reader:
        assert reader.version == 4 and reader.message_count == 20
        assert {t.name: t.count for t in reader.topics.values()} == {'/topic': 10, '/rosout': 10,
                                                                     '/parameter_events': 0}
        assert [(m.topic, m.timestamp, m.data) for m in reader.messages()] == [(t, s, d) for t, _, s, d in messages]
        assert reader.start_ns == messages[0][2] and reader.end_ns == messages[-1][2]
        assert reader.topics['/rosout'].offered_qos[0].durability == QosDurability.TRANSIENT_LOCAL  # metadata's
        qos = [d for d in reader.disagreements if d.subject is Subject.QOS]
        assert {d.where for d in qos} == {'topic /topic', 'topic /rosout', 'topic /parameter_events'}
        assert [d.subject for d in reader.disagreements] == [Subject.QOS] * 3  # counts, start and end agree
        assert 'depth 0' in qos[0].metadata and 'depth 10' in qos[0].stored
    summary = summarize(bag)
    assert summary.message_count == 20 and [t.count for t in summary.topics] == [0, 10, 10]
    info = _jointdep('bag', 'info', str(bag))
    assert info.returncode == 0, info.stderr
    assert 'Messages:          20' in info.stdout and 'Metadata version:  4' in info.stdout
    assert re.search(r'Topic: /topic +\| Type: std_msgs/msg/String +\| Count: 10 ', info.stdout), info.stdout
    assert 'Metadata differs:  topic /topic: offered_qos_profiles: history unknown, depth 0, deadline 0.000000000 s' \
        in info.stdout
    assert 'history keep_last, depth 10, deadline infinite' in info.stdout


@pytest.mark.parametrize('storage', [StoragePlugin.SQLITE3, StoragePlugin.MCAP], ids=['sqlite3', 'mcap'])
def test_foxy_bag_plays_every_message(processes: Any, ros_probe: Any, tmp_path: Path, storage: StoragePlugin) -> None:
    bag, messages = _foxy_bag(tmp_path, storage)
    code, output, received = _play(processes, ros_probe, [str(bag), '--rate', '5', '--topics', '/topic', 'rosout'],
                                   {'topic': String, 'rosout': Log})
    assert code == 0, output
    assert 'played 20 messages in 1 pass(es)' in output
    for topic in ('topic', 'rosout'):
        assert [d for t, d in received if t == topic] == [_padded(d) for t, _, _, d in messages if t == f'/{topic}']
    assert output.count('warning:') == 3  # the QoS text of each topic, once


def test_split_bag_starting_before_its_metadata_is_counted_from_the_first_stored_message(tmp_path: Path) -> None:
    bag, messages = _split_bag(tmp_path)
    first, start = messages[0][2], messages[7][2]
    with BagReader(bag) as reader:
        assert [f.name for f in reader.files] == [f'wbag_{i}.mcap' for i in range(5)]
        assert reader.message_count == 120 and reader.start_ns == first < start
        assert list(reader.topics) == sorted(SPLIT_TOPICS)  # stored without the leading slash
        assert [(m.topic, m.timestamp, m.data) for m in reader.messages()] == [(t, s, d) for t, _, s, d in messages]
        assert [m.timestamp for m in reader.messages(['/AAA'], start_ns=messages[50][2])] == \
            [s for t, _, s, _ in messages[50:] if t == 'AAA']
        assert reader.find('/AAA') == 'AAA' and reader.find('AAA') == 'AAA' and reader.find('/ZZZ') is None
        (disagreement,) = reader.disagreements  # the start, nothing else
        assert disagreement.subject is Subject.START
        assert str(disagreement) == (f'starting_time: {start // 10**9}.{start % 10**9:09d} in metadata.yaml, '
                                     f'{first // 10**9}.{first % 10**9:09d} in the storage files (the first message; '
                                     '0.035000000 s earlier)')
    info = _jointdep('bag', 'info', str(bag))
    assert info.returncode == 0, info.stderr
    assert 'Messages:          120' in info.stdout and 'Duration:          0.595000000s' in info.stdout
    assert info.stdout.count('starting_time:') == 1 and 'Metadata differs:  starting_time:' in info.stdout


def test_split_bag_plays_every_message_and_takes_topic_names_in_either_form(
        processes: Any, ros_probe: Any, tmp_path: Path) -> None:
    bag, messages = _split_bag(tmp_path)
    code, output, received = _play(processes, ros_probe, [str(bag)], {t: String for t in SPLIT_TOPICS})
    assert code == 0, output
    assert 'played 120 messages' in output
    for topic in SPLIT_TOPICS:  # each topic complete and in order (topics may interleave differently on arrival)
        assert [d for t, d in received if t == topic] == [_padded(d) for t, _, _, d in messages if t == topic]
    assert output.count('warning:') == 1 and 'warning: ' + str(bag) + ': starting_time:' in output

    # --topics and --remap with the stored name and with the slash; --start-offset from the first stored message
    code, output, received = _play(processes, ros_probe, [str(bag), '--topics', 'AAA', '/BBB', '--remap',
                                                          'AAA:=/renamed', '--start-offset', '0.3'],
                                   {'renamed': String, 'BBB': String})
    assert code == 0, output
    later = [m for m in messages if m[2] >= messages[0][2] + 300 * MS]
    assert [d for t, d in received if t == 'renamed'] == [_padded(d) for t, _, _, d in later if t == 'AAA']
    assert [d for t, d in received if t == 'BBB'] == [_padded(d) for t, _, _, d in later if t == 'BBB']
    assert f'played {sum(1 for m in later if m[0] in ("AAA", "BBB"))} messages' in output


def test_verify_says_complete_or_what_is_missing_and_damaged(tmp_path: Path) -> None:
    bag, messages = _split_bag(tmp_path)
    result = verify(bag)
    assert result.complete and result.read == 120 and [f.read for f in result.files] == [24] * 5
    assert [d.subject for d in result.disagreements] == [Subject.START]
    run = _jointdep('bag', 'info', '--verify', str(bag))
    assert run.returncode == 0, run.stdout + run.stderr
    assert 'read every message of 5 storage file(s): 120 messages' in run.stdout
    assert 'Complete:          yes' in run.stdout and run.stdout.count('starting_time:') == 1

    # the metadata promises more AAA messages than stored, and the third file is cut short
    metapath = bag / 'metadata.yaml'
    metadata = yaml.safe_load(metapath.read_text())
    metadata['rosbag2_bagfile_information']['topics_with_message_count'][0]['message_count'] = 30
    metapath.write_text(yaml.safe_dump(metadata))
    cut = bag / 'wbag_2.mcap'
    os.truncate(cut, cut.stat().st_size // 5)  # inside its one chunk, after the channel records
    result = verify(bag)
    assert not result.complete
    assert [f.problem is None for f in result.files] == [True, True, False, True, True]
    assert 0 < result.files[2].read < 24 and result.read == 96 + result.files[2].read
    reasons = result.reasons
    assert reasons[0].startswith(f'{cut}: truncated')
    assert 'topic AAA: 30 messages in metadata.yaml' in reasons[1]
    assert reasons[-1] == f'120 messages in metadata.yaml, {result.read} stored ({120 - result.read} missing)'
    run = _jointdep('bag', 'info', '--verify', str(bag))
    assert run.returncode == 1 and 'Complete:          no' in run.stdout
    assert f'wbag_2.mcap: {result.files[2].read} read, {result.files[2].read} in its index, DAMAGED' in run.stdout
    assert 'topic AAA: message_count: 30 in metadata.yaml' in run.stdout

    # reading stops at the damage: the messages before it in time, then the error naming the file
    with BagReader(bag) as reader:
        read = []
        with pytest.raises(BagError, match=rf'{cut}: truncated'):
            for message in reader.messages():
                read.append(message.data)
    assert read == [d for *_, d in messages[:48 + result.files[2].read]]


def test_non_cdr_serialization_is_refused_naming_the_topic(tmp_path: Path) -> None:
    bag, _ = _foxy_bag(tmp_path, StoragePlugin.MCAP)
    metapath = bag / 'metadata.yaml'
    metapath.write_text(metapath.read_text().replace('serialization_format: cdr', 'serialization_format: protobuf', 1))
    with pytest.raises(BagError, match=r"topic /topic: serialization format 'protobuf' is not supported \(only cdr\)"):
        BagReader(bag)
    run = _jointdep('bag', 'play', str(bag))
    assert run.returncode == 1 and "serialization format 'protobuf' is not supported" in run.stderr


@pytest.mark.parametrize('mode', [CompressionMode.FILE, CompressionMode.MESSAGE], ids=['file', 'message'])
@pytest.mark.parametrize('storage', [StoragePlugin.SQLITE3, StoragePlugin.MCAP], ids=['sqlite3', 'mcap'])
def test_zstd_compressed_bags_read_every_message(tmp_path: Path, storage: StoragePlugin,
                                                 mode: CompressionMode) -> None:
    bag = tmp_path / 'packed'
    messages = _talker()
    _write(bag, messages, storage=storage, compression=mode)
    with BagReader(bag) as reader:
        assert reader.message_count == 20 and reader.disagreements == []
        assert [(m.topic, m.data) for m in reader.messages()] == [(t, d) for t, _, _, d in messages]
    assert verify(bag).complete


def test_replay_of_a_split_foxy_bag_takes_every_observation(tmp_path: Path, ros_env: dict[str, str]) -> None:
    observations = [
        Observation(0, 'drawer', True, {'drawer': 0.0, 'key': 0.0}),
        Observation(1, 'drawer', False, {'drawer': 0.0, 'key': 1.45}),
        Observation(2, 'drawer', True, {'drawer': 0.0, 'key': 2.9}),
        Observation(3, 'key', False, {'drawer': 0.0, 'key': 2.9}),
        Observation(4, 'drawer', False, {'drawer': 0.0, 'key': 1.5}),
        Observation(5, 'drawer', True, {'drawer': 0.0, 'key': 0.4}),
    ]
    topic, msgtype = 'jointdep/observations', 'jointdep_msgs/msg/LockingObservation'
    messages = [(topic, msgtype, T0 + i * 100 * MS, serialize_message(observation_to_msg(o)))
                for i, o in enumerate(observations)]
    bag = tmp_path / 'observed'
    bag.mkdir()
    for index in range(2):
        _write(tmp_path / f'part{index}', messages[3 * index:3 * index + 3], storage=StoragePlugin.MCAP)
        shutil.move(tmp_path / f'part{index}' / f'part{index}.mcap', bag / f'observed_{index}.mcap')
    _v4_metadata(bag, ['observed_0.mcap', 'observed_1.mcap'], 'mcap', [_listed(topic, msgtype, 6, _foxy_qos(1))],
                 start=messages[2][2], end=messages[-1][2], count=6)
    # transient-local in the metadata, as the graph's observations are; the storage says volatile
    out = tmp_path / 'replayed.json'
    run = _jointdep('replay', str(bag), '--world', 'pr2_cabinet', '--no-cpd', '--rate', '10', '--json', str(out))
    assert run.returncode == 0, run.stdout + run.stderr
    assert f'jointdep replay: warning: {bag}: starting_time:' in run.stderr
    assert '6 observations' in run.stdout
    log = tmp_path / 'log.jsonl'
    append_observations(log, observations)
    posterior = _jointdep('posterior', '--world', 'pr2_cabinet', '--observations', str(log), '--no-cpd', '--json')
    assert posterior.returncode == 0, posterior.stderr
    expected, replayed = json.loads(posterior.stdout), json.loads(out.read_text())
    for joint, shares in expected['joints'].items():
        assert replayed['joints'][joint] == pytest.approx(shares, abs=1e-9)
    assert replayed['entropy_sum'] == pytest.approx(expected['entropy_sum'], abs=1e-9)
