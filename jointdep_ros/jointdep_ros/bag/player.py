"""Playing a bag back onto topics with its recorded timing and QoS, without deserializing anything.

`BagPlayer` is the library behind `jointdep bag play` and `jointdep replay`: a topic filter, topic
remaps, a rate, a start offset, optional /clock, and a callback after every published message. Each
message is published at `start + (stamp - first) / rate` on the monotonic clock (sleep until that
instant, never accumulated sleeps), so timing errors do not add up over a long bag.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from builtin_interfaces.msg import Time
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from .errors import BagError
from .qos import playback_profile
from .reader import BagMessage, BagReader, absolute_topic
from .types import TypeResolver

__all__ = ['BagPlayer', 'PlayStats', 'PlayedMessage', 'parse_remap']

_NS_PER_S = 1_000_000_000
_MAX_SLEEP = 0.05  # s; the longest sleep between checks of should_stop and /clock ticks


def parse_remap(text: str) -> tuple[str, str]:
    """`FROM:=TO` as (FROM, TO)."""
    source, sep, target = text.partition(':=')
    if not sep or not source or not target:
        raise BagError(f"remap {text!r}: expected FROM:=TO, e.g. /joint_states:=/recorded/joint_states")
    return source, target


@dataclass(frozen=True)
class PlayedMessage:
    """A message just published: output topic, recorded topic and type, bag timestamp, CDR bytes."""

    topic: str
    bag_topic: str
    msgtype: str
    timestamp: int
    data: bytes
    index: int
    lateness: float


@dataclass(frozen=True)
class PlayStats:
    """What a play did: messages published, passes over the bag, worst and mean lateness (s)."""

    published: int
    passes: int
    max_lateness: float
    mean_lateness: float
    stopped: bool


class BagPlayer:
    """Publishes a bag's messages through `node` (see the module docstring for the timing rule).

    `topics` selects recorded topics (all when empty); `remaps` maps recorded topic -> output topic;
    `start_offset` (s) skips the beginning of the bag; `clock_hz` > 0 also publishes the playback
    time on /clock (rosgraph_msgs/Clock) at that rate and before every message; `qos_overrides`
    maps output topic -> profile, replacing the recorded QoS.
    """

    def __init__(self, node: Node, bag: BagReader | Path | str, *, rate: float = 1.0, loop: bool = False,
                 topics: Collection[str] = (), remaps: Mapping[str, str] | None = None,
                 start_offset: float = 0.0, clock_hz: float = 0.0,
                 qos_overrides: Mapping[str, QoSProfile] | None = None) -> None:
        if not (math.isfinite(rate) and rate > 0):
            raise BagError(f'play: rate must be a positive number, got {rate}')
        if not (math.isfinite(start_offset) and start_offset >= 0):
            raise BagError(f'play: start_offset must be >= 0 s, got {start_offset}')
        if not (math.isfinite(clock_hz) and clock_hz >= 0):
            raise BagError(f'play: clock_hz must be >= 0, got {clock_hz}')
        self.bag = bag if isinstance(bag, BagReader) else BagReader(bag)
        try:
            self._setup(node, rate, loop, topics, dict(remaps or {}), start_offset, clock_hz, qos_overrides or {})
        except BaseException:
            if not isinstance(bag, BagReader):
                self.bag.close()
            raise

    def _setup(self, node: Node, rate: float, loop: bool, topics: Collection[str], remaps: dict[str, str],
               start_offset: float, clock_hz: float, overrides: Mapping[str, QoSProfile]) -> None:
        self._node = node
        self._rate = rate
        self._loop = loop
        self._start_ns = self.bag.start_ns + round(start_offset * _NS_PER_S)
        self._clock_period = 1.0 / clock_hz if clock_hz > 0 else 0.0
        topics = {absolute_topic(name) for name in topics}
        remaps = {absolute_topic(source): absolute_topic(target) for source, target in remaps.items()}
        self._selected = [t for t in self.bag.topics if not topics or t in topics]
        for name, what in ((topics, 'topics'), (remaps, 'remaps')):
            if unknown := sorted(set(name) - set(self.bag.topics)):
                raise BagError(f'{self.bag.path}: {what}: {", ".join(unknown)} not in the bag; it has '
                               f'{", ".join(self.bag.topics) or "no topics"}')
        self.outputs = {topic: remaps.get(topic, topic) for topic in self._selected}
        resolver = TypeResolver()
        classes: dict[str, type[Any]] = {}
        for topic in self._selected:
            msgtype = self.bag.topics[topic].msgtype
            try:
                classes[topic] = resolver.message_class(msgtype)
            except BagError as exc:
                raise BagError(f'{self.bag.path}: topic {topic}: {exc}') from exc
        self.publishers: dict[str, Publisher] = {}
        for topic in self._selected:
            output = self.outputs[topic]
            profile = overrides.get(output) or playback_profile(self.bag.topics[topic].offered_qos)
            self.publishers[topic] = node.create_publisher(classes[topic], output, profile)
        self._clock: Publisher | None = None
        if clock_hz > 0:
            self._clock = node.create_publisher(Clock, '/clock', QoSProfile(
                depth=1, reliability=ReliabilityPolicy.RELIABLE))

    def wait_for_subscribers(self, *, timeout: float, count: int = 1,
                             should_stop: Callable[[], bool] | None = None) -> bool:
        """Wait until every publisher has `count` matched subscriptions; False after `timeout` s or a stop.

        Volatile messages published before a subscriber is matched are lost, so callers that need
        every message wait here first.
        """
        deadline = time.monotonic() + timeout
        while True:
            if all(pub.get_subscription_count() >= count for pub in self.publishers.values()):
                return True
            if time.monotonic() >= deadline or (should_stop is not None and should_stop()):
                return False
            time.sleep(0.01)

    def _publish_clock(self, stamp: int) -> None:
        if self._clock is not None:
            sec, nanosec = divmod(stamp, _NS_PER_S)
            self._clock.publish(Clock(clock=Time(sec=sec, nanosec=nanosec)))

    def wait_for_acknowledgements(self, *, timeout: float) -> bool:
        """Wait until every reliable subscriber acknowledged every message; False after `timeout` s.

        Call it before closing, or the last messages may be lost when the process exits.
        """
        deadline = time.monotonic() + timeout
        publishers = list(self.publishers.values())
        return all(pub.wait_for_all_acked(Duration(seconds=max(0.0, deadline - time.monotonic())))
                   for pub in publishers)

    def _wait_until(self, target: float, stamp: int, origin: float, should_stop: Callable[[], bool]) -> bool:
        """Sleep until monotonic time `target` (bag time `stamp`), ticking /clock; False when asked to stop."""
        while True:
            if should_stop():
                return False
            now = time.monotonic()
            if now >= target:
                return True
            wake = min(target, now + _MAX_SLEEP)
            if self._clock is not None:
                elapsed = now - origin
                tick = origin + (math.floor(elapsed / self._clock_period) + 1) * self._clock_period
                if tick < wake:
                    time.sleep(max(0.0, tick - now))
                    bag_now = self._start_ns + round((time.monotonic() - origin) * self._rate * _NS_PER_S)
                    self._publish_clock(min(bag_now, stamp))
                    continue
            time.sleep(wake - now)

    def play(self, *, on_message: Callable[[PlayedMessage], None] | None = None,
             should_stop: Callable[[], bool] | None = None,
             before_message: Callable[[BagMessage], None] | None = None) -> PlayStats:
        """Publish the selected messages (again and again with `loop`) until done or `should_stop()`.

        `before_message` runs when a message is due, before it is published; the time it takes
        pauses the playback (the later messages keep their recorded spacing).
        Raises BagError naming the file if the bag is damaged, after publishing what came before.
        """
        context = self._node.context

        def stop() -> bool:
            return not context.ok() or (should_stop is not None and should_stop())

        published, passes, worst, total = 0, 0, 0.0, 0.0
        stopped = False
        while not stopped:
            origin = time.monotonic()
            passes += 1
            for message in self.bag.messages(self._selected, start_ns=self._start_ns):
                target = origin + (message.timestamp - self._start_ns) / _NS_PER_S / self._rate
                if not self._wait_until(target, message.timestamp, origin, stop):
                    stopped = True
                    break
                if before_message is not None:
                    paused = time.monotonic()
                    before_message(message)
                    shift = time.monotonic() - paused
                    origin, target = origin + shift, target + shift
                self._publish_clock(message.timestamp)
                self.publishers[message.topic].publish(message.data)
                lateness = time.monotonic() - target
                worst, total = max(worst, lateness), total + lateness
                if on_message is not None:
                    on_message(PlayedMessage(self.outputs[message.topic], message.topic, message.msgtype,
                                             message.timestamp, message.data, published, lateness))
                published += 1
            if not self._loop or published == 0:
                break
        return PlayStats(published, passes, worst, total / published if published else 0.0, stopped)

    def close(self) -> None:
        """Destroy the publishers and close the bag."""
        for publisher in self.publishers.values():
            self._node.destroy_publisher(publisher)
        self.publishers.clear()
        if self._clock is not None:
            self._node.destroy_publisher(self._clock)
            self._clock = None
        self.bag.close()
