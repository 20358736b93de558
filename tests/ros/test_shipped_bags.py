"""The bags shipped in bags/: standard rosbag2 (version 9, MCAP, zstd chunks), complete streams, the world inside.

Also what happens to a shipped bag cut in the middle: every tool reports it, naming the file.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml
from geometry_msgs.msg import WrenchStamped
from rclpy.serialization import deserialize_message
from rosbags.rosbag2 import Reader
from sensor_msgs.msg import JointState

from jointdep_core.world import parse_world
from jointdep_msgs.msg import LockingObservation
from jointdep_ros.bag import BagError, BagReader

BAGS = Path(__file__).resolve().parents[2] / 'bags'
SENSORS = {'/joint_states': ('sensor_msgs/msg/JointState', JointState, 100.0),
           '/ft/r_gripper_motor': ('geometry_msgs/msg/WrenchStamped', WrenchStamped, 1000.0)}
GRAPH = {'/jointdep/observations': 'jointdep_msgs/msg/LockingObservation',
         '/jointdep/action': 'jointdep_msgs/msg/ExplorationAction',
         '/jointdep/segments': 'jointdep_msgs/msg/JointSegmentation',
         '/jointdep/segments/latest': 'jointdep_msgs/msg/SegmentBorders',
         '/jointdep/belief': 'jointdep_msgs/msg/DependencyBelief',
         '/jointdep/belief/latest': 'jointdep_msgs/msg/DependencyBelief',
         '/jointdep/belief_markers': 'visualization_msgs/msg/MarkerArray',
         '/jointdep/progress': 'jointdep_msgs/msg/ExplorationProgress',
         '/fake_pr2/move_joints/refusals': 'jointdep_msgs/msg/GoalRefusal'}
CLOCK = {'/clock': 'rosgraph_msgs/msg/Clock'}     # fake_pr2's simulated time, as `jointdep explore` runs it
SHIPPED = {'pr2_cabinet_sweep': ('pr2_cabinet', {t: v[0] for t, v in SENSORS.items()}),
           'pr2_cabinet_explore': ('pr2_cabinet', {**{t: v[0] for t, v in SENSORS.items()}, **GRAPH, **CLOCK}),
           'random_env_7_explore': ('random_7', {**{t: v[0] for t, v in SENSORS.items()}, **GRAPH, **CLOCK})}


def _jointdep(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(['jointdep', *args], capture_output=True, text=True, timeout=120, env=dict(os.environ))


@pytest.mark.parametrize('name', sorted(SHIPPED))
def test_shipped_bag_is_rosbag2_version_9_mcap_with_zstd_chunks_and_its_world(name: str) -> None:
    path = BAGS / name
    metadata = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert metadata['version'] == 9
    assert metadata['storage_identifier'] == 'mcap'
    assert metadata['relative_file_paths'] == [f'{name}.mcap']
    assert b'\x04\x00\x00\x00zstd' in (path / f'{name}.mcap').read_bytes()  # the chunks' compression field
    world_name, topics = SHIPPED[name]
    with Reader(path) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == topics
        assert all(c.msgcount > 0 for c in reader.connections)
        assert reader.message_count == sum(c.msgcount for c in reader.connections)
    world = parse_world(yaml.safe_load(metadata['custom_data']['jointdep.world']), name)
    assert world.name == world_name
    if '/jointdep/observations' in topics:
        with BagReader(path) as bag:
            observations = [deserialize_message(m.data, LockingObservation)
                            for m in bag.messages(['/jointdep/observations'])]
        assert {o.step for o in observations} == set(range(31))  # the sweep (step 0) and 30 actions, each observed
        assert all(set(o.names) == set(world.names) and o.joint in world.names for o in observations)


@pytest.mark.parametrize('name', sorted(SHIPPED))
def test_shipped_sensor_streams_have_every_sample_at_their_rate(name: str) -> None:
    stamps: dict[str, list[int]] = {topic: [] for topic in SENSORS}
    with BagReader(BAGS / name) as bag:
        for message in bag.messages(list(SENSORS)):
            stamp = deserialize_message(message.data, SENSORS[message.topic][1]).header.stamp
            stamps[message.topic].append(stamp.sec * 10**9 + stamp.nanosec)
    for topic, values in stamps.items():
        gaps = np.diff(np.sort(np.array(values, dtype=np.int64))) / 1e9
        period = 1.0 / SENSORS[topic][2]
        if topic == '/joint_states' and name.endswith('_explore'):
            # every tick while a joint moves, every tenth while the robot idles (idle_state_rate 10 Hz)
            ticks = gaps / period
            np.testing.assert_allclose(ticks, np.round(ticks), atol=2e-4, err_msg=topic)
            assert ticks.min() >= 1 - 2e-4 and ticks.max() <= 10 + 2e-4, topic
            assert np.mean(np.isclose(ticks, 1.0)) > 0.5, topic     # most samples are of motions
        else:
            np.testing.assert_allclose(gaps, period, atol=2e-6, err_msg=topic)


def test_shipped_bags_total_under_20_mb() -> None:
    total = sum(f.stat().st_size for name in SHIPPED for f in (BAGS / name).iterdir())
    assert total < 20 * 10**6
    readme = (BAGS / 'README.md').read_text()
    assert all(f'jointdep replay bags/{name}' in readme for name in SHIPPED)


def _truncated(tmp_path: Path) -> Path:
    """pr2_cabinet_explore with its MCAP file cut in the middle."""
    bag = tmp_path / 'pr2_cabinet_explore'
    shutil.copytree(BAGS / 'pr2_cabinet_explore', bag)
    mcap = bag / 'pr2_cabinet_explore.mcap'
    data = mcap.read_bytes()
    mcap.write_bytes(data[:len(data) // 2])
    return bag


def test_truncated_shipped_bag_gives_the_messages_before_the_cut_then_an_error(tmp_path: Path) -> None:
    bag = _truncated(tmp_path)
    with Reader(BAGS / 'pr2_cabinet_explore') as reader:
        complete = reader.message_count
    with BagReader(bag) as reader:
        assert reader.problem is not None
        read = 0
        with pytest.raises(BagError, match=r'pr2_cabinet_explore\.mcap: truncated'):
            for _ in reader.messages():
                read += 1
    assert 0 < read < complete


def test_truncated_shipped_bag_is_reported_by_info_and_replay(tmp_path: Path, ros_env: dict[str, str]) -> None:
    bag = _truncated(tmp_path)
    info = _jointdep('bag', 'info', str(bag))
    assert info.returncode == 1
    assert 'Metadata version:  9' in info.stdout
    assert f'Damaged:           {bag}/pr2_cabinet_explore.mcap: truncated' in info.stdout
    replay = _jointdep('replay', str(bag))
    assert replay.returncode == 1
    assert 'Traceback' not in replay.stderr
    assert replay.stderr.startswith(f'jointdep replay: {bag}/pr2_cabinet_explore.mcap: truncated')
