"""`jointdep bag record` then `jointdep bag play`: the same bytes, order, topics, types, QoS and timing."""

from __future__ import annotations

import signal
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.rosbag2 import Reader
from std_msgs.msg import Header, String

from jointdep_msgs.msg import DependencyBelief, JointDependency, LockingObservation
from support import wait_until

RELIABLE = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
TOPICS = {  # topic -> (message class, QoS of the publisher in the test)
    '/chatter': (String, RELIABLE),
    '/jointdep/observations': (LockingObservation, RELIABLE),
    '/jointdep/belief': (DependencyBelief, LATCHED),
}
TYPE_NAMES = {'/chatter': 'std_msgs/msg/String', '/jointdep/observations': 'jointdep_msgs/msg/LockingObservation',
              '/jointdep/belief': 'jointdep_msgs/msg/DependencyBelief'}


def _message(topic: str, index: int) -> Any:
    header = Header(frame_id=f'frame{index}')
    header.stamp.sec = index
    if topic == '/chatter':
        return String(data=f'hello {index} ' + 'x' * (index % 7))
    if topic == '/jointdep/observations':
        return LockingObservation(header=header, step=index, joint='drawer', locked=index % 3 == 0,
                                  names=['drawer', 'key'], positions=[0.01 * index, 1.5], source='sim')
    joint = JointDependency(joint='drawer', candidates=['key', 'independent'],
                            probability=[0.5 + 0.004 * index, 0.5 - 0.004 * index], entropy=0.69)
    return DependencyBelief(header=header, observations=index, joints=[joint], entropy_sum=0.69)


def _play_and_collect(processes: Any, probe: Any, bag: Path, rate: float, count: int) -> list[tuple[str, bytes, int]]:
    """Play the bag with a subscriber per topic here; (topic, bytes, DDS receive time in ns) in arrival order."""
    received: list[tuple[str, bytes, int]] = []
    subscriptions = []
    for topic, (cls, qos) in TOPICS.items():
        subscriptions.append(probe.node.create_subscription(
            cls, topic, lambda data, info, t=topic: received.append((t, data, info['received_timestamp'])),
            qos, raw=True))
    player = processes.start(['jointdep', 'bag', 'play', str(bag), '--rate', str(rate), '--wait-subscribers', '15'],
                             name=f'play_rate{rate}')
    assert probe.spin_until(lambda: received, 30.0), processes.output(player)
    publishers = {t: probe.node.get_publishers_info_by_topic(t) for t in TOPICS}
    assert probe.spin_until(lambda: len(received) >= count or player.poll() is not None, 30.0)
    probe.spin_until(lambda: len(received) >= count, 2.0)
    assert player.wait(10) == 0, processes.output(player)
    for subscription in subscriptions:
        probe.node.destroy_subscription(subscription)
    durability = {t: {i.qos_profile.durability for i in infos} for t, infos in publishers.items()}
    assert durability['/jointdep/belief'] == {DurabilityPolicy.TRANSIENT_LOCAL}, durability
    assert durability['/chatter'] == {DurabilityPolicy.VOLATILE}, durability
    return received


def test_record_then_play_returns_every_message_byte_identical_in_order_and_on_time(
        processes: Any, ros_probe: Any, tmp_path: Path) -> None:
    node = ros_probe.node
    publishers = {topic: node.create_publisher(cls, topic, qos) for topic, (cls, qos) in TOPICS.items()}
    # A latched belief published before the recorder exists: a transient-local subscription still gets it.
    sent = [('/jointdep/belief', serialize_message(_message('/jointdep/belief', 0)))]
    publishers['/jointdep/belief'].publish(sent[0][1])

    bag = tmp_path / 'roundtrip'
    recorder = processes.start(['jointdep', 'bag', 'record', str(bag), '--topics', *TOPICS], name='record')
    assert wait_until(lambda: all(p.get_subscription_count() >= 1 for p in publishers.values()), 30.0), \
        processes.output(recorder)
    time.sleep(0.2)

    rng = np.random.default_rng(7)
    names = list(TOPICS)
    for index in range(1, 81):  # ~2 s of irregular traffic over the three topics
        topic = names[index % 3]
        data = serialize_message(_message(topic, index))
        publishers[topic].publish(data)
        sent.append((topic, data))
        time.sleep(float(rng.uniform(0.012, 0.038)))
    time.sleep(0.5)
    for publisher in publishers.values():  # or their latched belief would reach the playback subscribers
        node.destroy_publisher(publisher)
    assert processes.stop(recorder) == 0, processes.output(recorder)
    assert f'wrote {bag}: {len(sent)} messages' in processes.output(recorder), processes.output(recorder)

    metadata = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert metadata['version'] == 9 and metadata['storage_identifier'] == 'mcap'
    qos = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles']
           for t in metadata['topics_with_message_count']}
    assert [p['durability'] for p in qos['/jointdep/belief']] == ['transient_local']
    assert [p['reliability'] for p in qos['/chatter']] == ['reliable']
    with Reader(bag) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        definitions = {c.topic: c.msgdef.data for c in reader.connections}
        recorded = [(c.topic, bytes(data), stamp) for c, stamp, data in reader.messages()]
    assert types == TYPE_NAMES
    assert 'MSG: jointdep_msgs/JointDependency' in definitions['/jointdep/belief']
    assert 'float64[] positions' in definitions['/jointdep/observations']
    # DDS delivers the CDR payload padded to a multiple of 4 bytes; the bag keeps exactly what arrived.
    assert [(t, d) for t, d, _ in recorded] == [(t, d + bytes(-len(d) % 4)) for t, d in sent]
    assert all(deserialize_message(d, TOPICS[t][0]) == deserialize_message(e, TOPICS[t][0])
               for (t, d, _), (_, e) in zip(recorded, sent, strict=True))

    for rate in (1.0, 2.0):
        played = _play_and_collect(processes, ros_probe, bag, rate, len(sent))
        assert [(t, d) for t, d, _ in played] == [(t, d) for t, d, _ in recorded], f'rate {rate}'
        expected = (np.array([s for _, _, s in recorded]) - recorded[0][2]) / 1e9 / rate
        arrived = (np.array([s for _, _, s in played]) - played[0][2]) / 1e9
        error = np.abs(arrived - expected)
        print(f'rate {rate}: span {arrived[-1]:.3f} s (bag {expected[-1]:.3f} s), timing error mean '
              f'{error.mean() * 1e3:.3f} ms, max {error.max() * 1e3:.3f} ms over {len(error)} messages')
        assert error.max() < 0.005, f'rate {rate}: worst timing error {error.max() * 1e3:.2f} ms'


def test_sigterm_during_recording_leaves_a_complete_readable_bag(processes: Any, ros_probe: Any,
                                                                  tmp_path: Path) -> None:
    publisher = ros_probe.node.create_publisher(String, '/chatter', RELIABLE)
    bag = tmp_path / 'terminated'
    recorder = processes.start(['jointdep', 'bag', 'record', str(bag), '--all'], name='record')
    assert wait_until(lambda: publisher.get_subscription_count() >= 1, 30.0), processes.output(recorder)
    sent = []
    for index in range(60):
        data = serialize_message(String(data=f'message {index}'))
        publisher.publish(data)
        sent.append(data + bytes(-len(data) % 4))
        time.sleep(0.01)
    time.sleep(0.3)
    recorder.send_signal(signal.SIGTERM)
    assert recorder.wait(10) == 0, processes.output(recorder)
    with Reader(bag) as reader:
        assert {c.topic for c in reader.connections} == {'/chatter'}  # --all leaves /rosout, /parameter_events out
        assert [bytes(data) for _, _, data in reader.messages()] == sent
    assert f'wrote {bag}: 60 messages (/chatter: 60)' in processes.output(recorder)
