"""`jointdep replay` on small hand-made bags: the belief equals `jointdep posterior`, and every bad input is reported.

Also the pieces the replay added to the bag tools: zstd chunks and custom data in the recorder, the
player's pause before a message.
"""

from __future__ import annotations

import fcntl
import json
import os
import re
import subprocess
import tempfile
from pathlib import Path
from typing import Any

import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import StoragePlugin, Writer
from std_msgs.msg import String

from jointdep_core.observations import Observation, append_observations
from jointdep_core.world import load_world, world_to_yaml
from jointdep_ros.bag import BagPlayer, BagReader, BagRecorder, PlayedMessage
from jointdep_ros.bag.qos import qos_from_profile
from jointdep_ros.bag.types import TypeResolver
from jointdep_ros.conversions import observation_to_msg
from jointdep_node.qos import observation_qos
from jointdep_ros.cli.replay import PRIVATE_DOMAINS
from jointdep_ros.replay import WORLD_KEY
from support import RosProbe

T0 = 1_700_000_000 * 10**9
OBSERVATIONS = [  # pr2_cabinet: the drawer opens only with the key in [1.27, 1.62]
    Observation(0, 'drawer', True, {'drawer': 0.0, 'key': 0.0}),
    Observation(1, 'drawer', False, {'drawer': 0.0, 'key': 1.45}),
    Observation(2, 'drawer', True, {'drawer': 0.0, 'key': 2.9}),
    Observation(3, 'key', False, {'drawer': 0.0, 'key': 2.9}),
    Observation(4, 'drawer', False, {'drawer': 0.0, 'key': 1.5}),
    Observation(5, 'drawer', True, {'drawer': 0.0, 'key': 0.4}),
]


def _bag(path: Path, messages: list[tuple[str, str, bytes]], *, world: str | None) -> Path:
    """A bag as our recorder writes it: (topic, type, CDR bytes) 0.1 s apart, the world's YAML in custom_data."""
    resolver = TypeResolver()
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    if world is not None:
        writer.set_custom_data(WORLD_KEY, world)
    with writer:
        connections: dict[str, Any] = {}
        for index, (topic, msgtype, data) in enumerate(messages):
            if topic not in connections:
                msgdef, digest = resolver.definition(msgtype)
                connections[topic] = writer.add_connection(topic, msgtype, msgdef=msgdef, rihs01=digest,
                                                           offered_qos_profiles=[qos_from_profile(observation_qos())])
            writer.write(connections[topic], T0 + index * 100_000_000, data)
    return path


def _observation_messages() -> list[tuple[str, str, bytes]]:
    return [('/jointdep/observations', 'jointdep_msgs/msg/LockingObservation',
             serialize_message(observation_to_msg(o))) for o in OBSERVATIONS]


def _jointdep(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(['jointdep', *args], capture_output=True, text=True, timeout=120, env=dict(os.environ))


def test_replayed_observations_give_the_posterior_of_the_posterior_verb(tmp_path: Path,
                                                                         ros_env: dict[str, str]) -> None:
    bag = _bag(tmp_path / 'obs', _observation_messages(), world=world_to_yaml(load_world('pr2_cabinet')))
    out = tmp_path / 'replayed.json'
    replay = _jointdep('replay', str(bag), '--no-cpd', '--rate', '10', '--json', str(out))
    assert replay.returncode == 0, replay.stdout + replay.stderr
    log = tmp_path / 'log.jsonl'
    append_observations(log, OBSERVATIONS)
    posterior = _jointdep('posterior', '--world', 'pr2_cabinet', '--observations', str(log), '--no-cpd', '--json')
    assert posterior.returncode == 0, posterior.stderr
    expected, replayed = json.loads(posterior.stdout), json.loads(out.read_text())
    assert replayed.keys() == expected.keys()
    for joint, shares in expected['joints'].items():
        assert replayed['joints'][joint] == pytest.approx(shares, abs=1e-9)
    assert replayed['entropy_sum'] == pytest.approx(expected['entropy_sum'], abs=1e-9)
    assert expected['joints']['drawer']['key'] > 0.8  # the observations say the key locks the drawer (prior 0.3)
    assert 'the bag holds no /jointdep/belief to compare with' in replay.stdout


def test_replay_of_a_missing_bag_names_it(tmp_path: Path) -> None:
    run = _jointdep('replay', str(tmp_path / 'nope'))
    assert run.returncode == 1
    assert run.stderr.strip() == f'jointdep replay: {tmp_path / "nope"}: no such bag (neither a bag directory nor a ' \
                                 'storage file)'


def test_replay_of_a_folder_without_metadata_names_it(tmp_path: Path) -> None:
    (tmp_path / 'empty').mkdir()
    run = _jointdep('replay', str(tmp_path / 'empty'))
    assert run.returncode == 1
    assert f'{tmp_path / "empty"}/metadata.yaml: metadata.yaml is missing' in run.stderr


def test_replay_without_a_world_asks_for_one(tmp_path: Path) -> None:
    bag = _bag(tmp_path / 'noworld', _observation_messages(), world=None)
    run = _jointdep('replay', str(bag))
    assert run.returncode == 1
    assert f'{bag}: the metadata holds no world (custom_data jointdep.world); pass --world' in run.stderr


def test_replay_with_a_broken_world_names_the_bag_and_the_key(tmp_path: Path) -> None:
    bag = _bag(tmp_path / 'badworld', _observation_messages(), world='name: x\njoints: [1, 2]\n')
    run = _jointdep('replay', str(bag))
    assert run.returncode == 1
    assert f'{bag}: metadata custom_data jointdep.world' in run.stderr
    assert 'Traceback' not in run.stderr


def test_replay_of_a_bag_without_sensor_data_or_observations_says_what_it_has(tmp_path: Path) -> None:
    bag = _bag(tmp_path / 'chatter', [('/chatter', 'std_msgs/msg/String', serialize_message(String(data='hi')))],
               world=world_to_yaml(load_world('pr2_cabinet')))
    run = _jointdep('replay', str(bag))
    assert run.returncode == 1
    assert (f'{bag}: none of /joint_states, /jointdep/observations is in the bag; it has '
            '/chatter') in run.stderr


def test_replay_rejects_a_rate_that_is_not_positive(tmp_path: Path) -> None:
    bag = _bag(tmp_path / 'obs', _observation_messages(), world=world_to_yaml(load_world('pr2_cabinet')))
    run = _jointdep('replay', str(bag), '--rate', '0')
    assert run.returncode == 1
    assert 'jointdep replay: replay: rate must be a positive number, got 0.0' in run.stderr


def test_recorder_writes_zstd_chunks_and_custom_data(tmp_path: Path, ros_probe: RosProbe) -> None:
    node = ros_probe.node
    publisher = node.create_publisher(String, 'chatter', QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE))
    recorder = BagRecorder(node, tmp_path / 'bag', topics=[f'{ros_probe.namespace}/chatter'], compress=True,
                           custom_data={'jointdep.note': 'multi\nline: text'})
    assert ros_probe.spin_until(lambda: publisher.get_subscription_count() > 0, 10.0)
    for index in range(20):
        publisher.publish(String(data=f'm{index}'))
    assert ros_probe.spin_until(lambda: recorder.message_count == 20, 10.0)
    recorder.close()
    assert b'\x04\x00\x00\x00zstd' in (tmp_path / 'bag' / 'bag.mcap').read_bytes()
    with BagReader(tmp_path / 'bag') as bag:
        assert bag.custom_data == {'jointdep.note': 'multi\nline: text'}
        assert [m.data for m in bag.messages()] == [serialize_message(String(data=f'm{i}')) for i in range(20)]


def test_record_cli_rejects_custom_data_without_a_value(tmp_path: Path) -> None:
    run = _jointdep('bag', 'record', str(tmp_path / 'b'), '--topics', '/x', '--custom-data', 'novalue')
    assert run.returncode == 1
    assert "jointdep bag record: record: --custom-data 'novalue': expected KEY=VALUE" in run.stderr
    assert not (tmp_path / 'b').exists()


class _FakeClock:
    """A monotonic clock that moves only when the player sleeps (or a callback says time passed)."""

    def __init__(self) -> None:
        self.t = 1000.0

    def now(self) -> float:
        return self.t

    def sleep(self, seconds: float) -> None:
        self.t += max(0.0, seconds)


def test_player_pauses_for_the_time_taken_before_a_message(tmp_path: Path, ros_probe: RosProbe) -> None:
    bag = _bag(tmp_path / 'five', [('/chatter', 'std_msgs/msg/String', serialize_message(String(data=str(i))))
                                   for i in range(5)], world=None)
    clock = _FakeClock()
    sent: list[float] = []

    def before(message: Any) -> None:
        if message.data == serialize_message(String(data='2')):
            clock.sleep(0.3)       # the callback took 0.3 s

    def after(message: PlayedMessage) -> None:
        sent.append(clock.now())

    player = BagPlayer(ros_probe.node, bag, now=clock.now, sleep=clock.sleep)
    try:
        player.play(before_message=before, on_message=after)
    finally:
        player.close()
    gaps = [b - a for a, b in zip(sent, sent[1:])]
    assert gaps[1] == pytest.approx(0.4, abs=1e-9)  # 0.1 s of recorded spacing plus the 0.3 s pause
    assert [gaps[0], *gaps[2:]] == pytest.approx([0.1, 0.1, 0.1], abs=1e-9)  # the spacing after it is kept


LEFT_FREE = 16       # private domain ids the test below leaves free for the tests running beside it


def test_replay_takes_a_private_domain_no_other_process_holds(tmp_path: Path) -> None:
    """Its random private domain is claimed like a test's: a suite beside it once took its observations."""
    held = []
    # all but LEFT_FREE: a replay that ignored the locks would land on a held id 7 times in 8, and the tests
    # beside this one (each holding one id at a time) still find a free one
    for domain in PRIVATE_DOMAINS[:-LEFT_FREE]:
        fd = os.open(os.path.join(tempfile.gettempdir(), f'jointdep-ros-domain-{domain}.lock'), os.O_CREAT | os.O_RDWR)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            held.append((domain, fd))
        except BlockingIOError:
            os.close(fd)
    try:
        bag = _bag(tmp_path / 'obs', _observation_messages(), world=world_to_yaml(load_world('pr2_cabinet')))
        run = _jointdep('replay', str(bag), '--no-cpd', '--rate', '10')
        found = re.search(r'domain (\d+)', run.stdout)
        if run.returncode == 0:
            assert found is not None and int(found.group(1)) not in {d for d, _ in held}, run.stdout
        else:                                    # the one left was taken by a test beside this one
            assert 'is held by another process: choose one with --domain-id' in run.stderr, run.stderr
    finally:
        for _domain, fd in held:
            os.close(fd)
