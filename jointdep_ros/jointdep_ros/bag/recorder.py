"""Recording topics into an MCAP rosbag2 bag (metadata version 9) without deserializing anything.

Topics are discovered periodically; each one is subscribed raw as soon as it has a publisher, with
QoS that matches all its publishers, and the publishers' offered profiles go into the bag so that
playback (ours or `ros2 bag play`) offers them again.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping
from functools import partial
from pathlib import Path
from typing import Any

from rclpy.node import Node
from rclpy.subscription import Subscription
from rosbags.interfaces import Connection
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer, WriterError

from .errors import BagError
from .qos import qos_from_profile, subscription_profile
from .reader import absolute_topic
from .types import TypeResolver

__all__ = ['BagRecorder', 'EXCLUDED_FROM_ALL']

# Topics every node has; `--all` leaves them (and hidden topics) out unless named explicitly.
EXCLUDED_FROM_ALL = frozenset({'/rosout', '/parameter_events'})


def _hidden(topic: str) -> bool:
    return any(part.startswith('_') for part in topic.split('/'))


class BagRecorder:
    """Subscribes raw to the chosen topics as they appear and writes every message to a new bag.

    `topics` names the topics to record; `all_topics` records every topic except hidden ones and
    EXCLUDED_FROM_ALL. `compress` zstd-compresses the MCAP chunks (the storage's own compression,
    readable by every MCAP reader and `ros2 bag play`); `custom_data` goes into metadata.yaml under
    `custom_data`. Runs in the executor spinning `node`; call `close()` to finish the bag (also after
    errors or signals: a closed bag is complete and readable).
    """

    def __init__(self, node: Node, path: Path | str, *, topics: Collection[str] = (), all_topics: bool = False,
                 discovery_period: float = 0.5, subscription_depth: int = 1000, compress: bool = False,
                 custom_data: Mapping[str, str] | None = None,
                 on_subscribe: Callable[[str, str], None] | None = None,
                 on_skip: Callable[[str, str], None] | None = None) -> None:
        if bool(topics) == all_topics:
            raise BagError('record: give either topics or all_topics, not both or neither')
        if not discovery_period > 0:
            raise BagError(f'record: discovery_period must be > 0 s, got {discovery_period}')
        if subscription_depth < 1:
            raise BagError(f'record: subscription_depth must be >= 1, got {subscription_depth}')
        self.path = Path(path)
        self._node = node
        self._wanted = frozenset(absolute_topic(name) for name in topics)
        self._all = all_topics
        self._depth = subscription_depth
        self._on_subscribe = on_subscribe
        self._on_skip = on_skip
        self._resolver = TypeResolver()
        self._subscriptions: dict[str, Subscription] = {}
        self._connections: dict[str, Connection] = {}
        self._skipped: set[str] = set()
        self.counts: dict[str, int] = {}
        try:
            self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
            if compress:
                self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
            for key, value in (custom_data or {}).items():
                self._writer.set_custom_data(key, value)
            self._writer.open()
        except (WriterError, OSError) as exc:
            raise BagError(f'{self.path}: cannot create the bag: {exc}') from exc
        self._open = True
        self._timer = node.create_timer(discovery_period, self.discover)
        self.discover()

    @property
    def message_count(self) -> int:
        """Messages written so far."""
        return sum(self.counts.values())

    def _wants(self, topic: str) -> bool:
        if self._all:
            return topic not in EXCLUDED_FROM_ALL and not _hidden(topic)
        return topic in self._wanted

    def discover(self) -> None:
        """Subscribe to every wanted topic that has publishers and is not recorded yet."""
        if not self._open:
            return
        for topic, types in self._node.get_topic_names_and_types():
            if topic in self._subscriptions or topic in self._skipped or not self._wants(topic):
                continue
            publishers = self._node.get_publishers_info_by_topic(topic)
            if publishers:
                self._subscribe(topic, types[0], publishers, several=len(types) > 1)

    def _skip(self, topic: str, reason: str) -> None:
        self._skipped.add(topic)
        if self._on_skip is not None:
            self._on_skip(topic, reason)

    def _subscribe(self, topic: str, msgtype: str, publishers: list[Any], *, several: bool) -> None:
        if several:
            self._skip(topic, 'it has publishers of several types')
            return
        try:
            message_class = self._resolver.message_class(msgtype)
            msgdef, computed_hash = self._resolver.definition(msgtype)
        except BagError as exc:
            self._skip(topic, str(exc))
            return
        offered = [qos_from_profile(info.qos_profile) for info in publishers]
        hashes = {str(info.topic_type_hash) for info in publishers} - {'', 'RIHS01_' + '0' * 64}
        connection = self._writer.add_connection(
            topic, msgtype, msgdef=msgdef, rihs01=hashes.pop() if len(hashes) == 1 else computed_hash,
            offered_qos_profiles=offered)
        self.counts[topic] = 0
        self._connections[topic] = connection
        self._subscriptions[topic] = self._node.create_subscription(
            message_class, topic, partial(self._on_message, connection, topic),
            subscription_profile(offered, depth=self._depth), raw=True)
        if self._on_subscribe is not None:
            self._on_subscribe(topic, msgtype)

    def _on_message(self, connection: Connection, topic: str, data: bytes, info: dict[str, int]) -> None:
        """Write the message, then every message already waiting on the same subscription.

        Taking the queued ones here, instead of one per executor wake-up, costs a fraction of the
        executor's per-callback overhead, so a 1 kHz stream is recorded without loss on a busy machine.
        """
        if not self._open:
            return
        self._write(connection, data, info)
        subscription = self._subscriptions.get(topic)
        if subscription is not None:
            self._drain(connection, subscription)

    def _drain(self, connection: Connection, subscription: Subscription) -> None:
        """Write every message already waiting on `subscription`."""
        with subscription.handle:
            while True:
                taken = subscription.handle.take_message(subscription.msg_type, True)
                if taken is None:
                    return
                self._write(connection, taken[0], taken[1])

    def _write(self, connection: Connection, data: bytes, info: dict[str, int]) -> None:
        stamp = info.get('received_timestamp') or self._node.get_clock().now().nanoseconds
        self._writer.write(connection, stamp, data)
        self.counts[connection.topic] += 1

    def close(self) -> None:
        """Write what the subscriptions received but the executor has not handed over, then finish the bag.

        So every message a publisher saw acknowledged before the stop is in the bag. Idempotent.
        """
        if not self._open:
            return
        self._node.destroy_timer(self._timer)
        for topic, subscription in self._subscriptions.items():
            try:
                self._drain(self._connections[topic], subscription)
            except RuntimeError:  # rclpy's RCLError / InvalidHandle: the context is already shut down
                break
        self._open = False
        for subscription in self._subscriptions.values():
            self._node.destroy_subscription(subscription)
        self._subscriptions.clear()
        try:
            self._writer.close()
        except (WriterError, OSError) as exc:
            raise BagError(f'{self.path}: cannot finish the bag: {exc}') from exc
