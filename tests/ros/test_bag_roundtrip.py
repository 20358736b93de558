"""`jointdep bag record` then `jointdep bag play`: the same bytes, order, topics, types and QoS.

Every wait is for something observable (a publisher's messages acknowledged, a subscriber's count,
a process's exit); the playback timing is measured by tests/bench/bench_bag_playback.py, not here.
"""

from __future__ import annotations

import re
import signal
from pathlib import Path
from typing import Any

import yaml
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.rosbag2 import Reader
from std_msgs.msg import Header, String

from jointdep_msgs.msg import DependencyBelief, JointDependency, LockingObservation
from support import wait_until

RELIABLE = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)
# Deep enough for a burst: a keep-last-1 writer or reader drops what the other side has not taken yet.
LATCHED = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
TOPICS = {  # topic, relative to the test's namespace -> (message class, QoS of the publisher in the test)
    'chatter': (String, RELIABLE),
    'jointdep/observations': (LockingObservation, RELIABLE),
    'jointdep/belief': (DependencyBelief, LATCHED),
}
TYPE_NAMES = {'chatter': 'std_msgs/msg/String', 'jointdep/observations': 'jointdep_msgs/msg/LockingObservation',
              'jointdep/belief': 'jointdep_msgs/msg/DependencyBelief'}


def _message(topic: str, index: int) -> Any:
    header = Header(frame_id=f'frame{index}')
    header.stamp.sec = index
    if topic == 'chatter':
        return String(data=f'hello {index} ' + 'x' * (index % 7))
    if topic == 'jointdep/observations':
        return LockingObservation(header=header, step=index, joint='drawer', locked=index % 3 == 0,
                                  names=['drawer', 'key'], positions=[0.01 * index, 1.5], source='sim')
    joint = JointDependency(joint='drawer', candidates=['key', 'independent'],
                            probability=[0.5 + 0.004 * index, 0.5 - 0.004 * index], entropy=0.69)
    return DependencyBelief(header=header, observations=index, joints=[joint], entropy_sum=0.69)


def _play_and_collect(processes: Any, probe: Any, bag: Path) -> list[tuple[str, bytes, int]]:
    """Play the bag to subscribers here; every (topic, bytes, source stamp) in arrival order.

    The player waits for subscribers, so its publishers are inspected before any subscription
    exists; then the subscriptions start the playback, and after the player's exit the test waits
    for as many messages as it says it played.
    """
    player = processes.start(['jointdep', 'bag', 'play', str(bag), '--wait-subscribers', '60'], name='play')
    assert probe.spin_until(lambda: all(probe.node.get_publishers_info_by_topic(t) for t in TOPICS), 30.0), \
        processes.output(player)
    publishers = {t: probe.node.get_publishers_info_by_topic(t) for t in TOPICS}
    durability = {t: {i.qos_profile.durability for i in infos} for t, infos in publishers.items()}
    assert durability['jointdep/belief'] == {DurabilityPolicy.TRANSIENT_LOCAL}, durability
    assert durability['chatter'] == {DurabilityPolicy.VOLATILE}, durability
    received: list[tuple[str, bytes, int]] = []
    subscriptions = [probe.node.create_subscription(
        cls, topic, lambda data, info, t=topic: received.append((t, data, info['source_timestamp'])), qos, raw=True)
        for topic, (cls, qos) in TOPICS.items()]
    assert probe.spin_until(lambda: player.poll() is not None, 60.0), processes.output(player)
    assert player.returncode == 0, processes.output(player)
    played = re.search(r'played (\d+) messages', processes.output(player))
    assert played is not None, processes.output(player)
    assert probe.spin_until(lambda: len(received) >= int(played.group(1)), 20.0), processes.output(player)
    for subscription in subscriptions:
        probe.node.destroy_subscription(subscription)
    return received


def test_record_then_play_returns_every_message_byte_identical_and_in_order(
        processes: Any, ros_probe: Any, ros_namespace: str, tmp_path: Path) -> None:
    node = ros_probe.node
    prefix = f'{ros_namespace}/'                # the recorder takes and stores the topics' full names
    publishers = {topic: node.create_publisher(cls, topic, qos) for topic, (cls, qos) in TOPICS.items()}
    # A latched belief published before the recorder exists: a transient-local subscription still gets it.
    sent = [('jointdep/belief', serialize_message(_message('jointdep/belief', 0)))]
    publishers['jointdep/belief'].publish(sent[0][1])

    bag = tmp_path / 'roundtrip'
    recorder = processes.start(['jointdep', 'bag', 'record', str(bag), '--topics', *(prefix + t for t in TOPICS)],
                               name='record')
    assert wait_until(lambda: all(p.get_subscription_count() >= 1 for p in publishers.values()), 30.0), \
        processes.output(recorder)
    assert publishers['jointdep/belief'].wait_for_all_acked(Duration(seconds=10))  # the recorder has it first

    names = list(TOPICS)
    for index in range(1, 81):  # a burst over the three topics
        topic = names[index % 3]
        data = serialize_message(_message(topic, index))
        publishers[topic].publish(data)
        sent.append((topic, data))
    for topic, publisher in publishers.items():  # every message reached the recorder, which drains on stop
        assert publisher.wait_for_all_acked(Duration(seconds=30)), topic
    for publisher in publishers.values():  # or their latched belief would reach the playback subscribers
        node.destroy_publisher(publisher)
    assert processes.stop(recorder) == 0, processes.output(recorder)
    assert f'wrote {bag}: {len(sent)} messages' in processes.output(recorder), processes.output(recorder)

    metadata = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert metadata['version'] == 9 and metadata['storage_identifier'] == 'mcap'
    qos = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles']
           for t in metadata['topics_with_message_count']}
    assert [p['durability'] for p in qos[prefix + 'jointdep/belief']] == ['transient_local']
    assert [p['reliability'] for p in qos[prefix + 'chatter']] == ['reliable']
    with Reader(bag) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        definitions = {c.topic.removeprefix(prefix): c.msgdef.data for c in reader.connections}
        recorded = [(c.topic.removeprefix(prefix), bytes(data), stamp) for c, stamp, data in reader.messages()]
    assert types == {prefix + topic: name for topic, name in TYPE_NAMES.items()}
    assert 'MSG: jointdep_msgs/JointDependency' in definitions['jointdep/belief']
    assert 'float64[] positions' in definitions['jointdep/observations']
    # DDS delivers the CDR payload padded to a multiple of 4 bytes; the bag keeps exactly what arrived, per
    # topic in the order sent (across topics, the order is the recorder's order of arrival).
    for topic, (cls, _) in TOPICS.items():
        mine = [d for t, d, _ in recorded if t == topic]
        theirs = [d for t, d in sent if t == topic]
        assert mine == [d + bytes(-len(d) % 4) for d in theirs], topic
        assert [deserialize_message(d, cls) for d in mine] == [deserialize_message(d, cls) for d in theirs]
    assert len(recorded) == len(sent)

    played = _play_and_collect(processes, ros_probe, bag)
    assert len(played) == len(recorded)
    # Subscriptions of different topics are served in any order here, so the player's order is the order of
    # the publishers' source stamps; per topic it is also the order of arrival.
    assert [(t, d) for t, d, _ in sorted(played, key=lambda m: m[2])] == [(t, d) for t, d, _ in recorded]
    for topic in TOPICS:
        assert [d for t, d, _ in played if t == topic] == [d for t, d, _ in recorded if t == topic], topic


def test_sigterm_during_recording_leaves_a_complete_readable_bag(processes: Any, ros_probe: Any, ros_namespace: str,
                                                                  tmp_path: Path) -> None:
    """`--all` records any graph on the domain, so only this test's namespace is looked at."""
    publisher = ros_probe.node.create_publisher(String, 'chatter', RELIABLE)
    bag = tmp_path / 'terminated'
    recorder = processes.start(['jointdep', 'bag', 'record', str(bag), '--all'], name='record')
    assert wait_until(lambda: publisher.get_subscription_count() >= 1, 30.0), processes.output(recorder)
    sent = []
    for index in range(60):
        data = serialize_message(String(data=f'message {index}'))
        publisher.publish(data)
        sent.append(data + bytes(-len(data) % 4))
    assert publisher.wait_for_all_acked(Duration(seconds=10))  # all 60 reached the recorder, which drains on stop
    recorder.send_signal(signal.SIGTERM)
    assert recorder.wait(10) == 0, processes.output(recorder)
    chatter = f'{ros_namespace}/chatter'
    with Reader(bag) as reader:
        topics = {c.topic for c in reader.connections}
        assert {t for t in topics if t.startswith(f'{ros_namespace}/')} == {chatter}
        assert not topics & {'/rosout', '/parameter_events'}           # --all leaves them out
        assert [bytes(data) for c, _, data in reader.messages() if c.topic == chatter] == sent
    assert f'{chatter}: 60' in processes.output(recorder)
