"""Playing a bag back onto topics with its recorded timing and QoS, without deserializing anything.

`BagPlayer` is the library behind `jointdep bag play` and `jointdep replay`: a topic filter, topic
remaps, a namespace for everything played, a rate, a start offset, optional /clock, and a callback
after every published message. Each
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
from rclpy.exceptions import InvalidTopicNameException
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from .errors import BagError
from .qos import playback_profile
from .reader import BagMessage, BagReader, absolute_topic
from .types import TypeResolver

__all__ = ['BagPlayer', 'PlayStats', 'PlayedMessage', 'in_namespace', 'parse_remap']

_NS_PER_S = 1_000_000_000
_MAX_SLEEP = 0.05  # s; the longest sleep between checks of should_stop and /clock ticks
_SAME_INSTANT = 1e-6  # s; a /clock tick this close to a message is the message's own /clock


def parse_remap(text: str) -> tuple[str, str]:
    """`FROM:=TO` as (FROM, TO)."""
    source, sep, target = text.partition(':=')
    if not sep or not source or not target:
        raise BagError(f"remap {text!r}: expected FROM:=TO, e.g. /joint_states:=/recorded/joint_states")
    return source, target


def in_namespace(namespace: str, topic: str) -> str:
    """`topic` (absolute or relative) moved under `namespace` (`/cabinet1`, `cabinet1/`; '' is the root)."""
    prefix = namespace.strip('/')
    name = absolute_topic(topic)
    return f'/{prefix}{name}' if prefix else name


def _publisher(node: Node, cls: type[Any], output: str, profile: QoSProfile, what: str) -> Publisher:
    """A publisher of `cls` on `output`; a name ROS refuses is a BagError naming `what` was to be played there."""
    try:
        return node.create_publisher(cls, output, profile)
    except InvalidTopicNameException as exc:
        reason = str(exc).splitlines()[0].removeprefix('Invalid topic name: ').rstrip(':')
        raise BagError(f'play: {what} cannot be played on {output!r}: {reason}') from None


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
    `namespace` then moves every output topic and /clock under it, absolute names included (a bag
    stores full names: `/chatter` in `/cabinet1` is played on `/cabinet1/chatter`);
    `start_offset` (s) skips the beginning of the bag; `clock_hz` > 0 also publishes the playback
    time on /clock (rosgraph_msgs/Clock) at that rate and before every message; `qos_overrides`
    maps output topic (after the namespace) -> profile, replacing the recorded QoS. Topic names may be given as the bag
    stores them or with/without the leading slash. `now` and `sleep` are the monotonic clock the
    schedule runs on (a test passes a simulated one, so it checks the schedule without wall time).
    """

    def __init__(self, node: Node, bag: BagReader | Path | str, *, rate: float = 1.0, loop: bool = False,
                 topics: Collection[str] = (), remaps: Mapping[str, str] | None = None, namespace: str = '',
                 start_offset: float = 0.0, clock_hz: float = 0.0,
                 qos_overrides: Mapping[str, QoSProfile] | None = None,
                 now: Callable[[], float] = time.monotonic, sleep: Callable[[float], None] = time.sleep) -> None:
        if not (math.isfinite(rate) and rate > 0):
            raise BagError(f'play: rate must be a positive number, got {rate}')
        if not (math.isfinite(start_offset) and start_offset >= 0):
            raise BagError(f'play: start_offset must be >= 0 s, got {start_offset}')
        if not (math.isfinite(clock_hz) and clock_hz >= 0):
            raise BagError(f'play: clock_hz must be >= 0, got {clock_hz}')
        self._now, self._sleep = now, sleep
        self.bag = bag if isinstance(bag, BagReader) else BagReader(bag)
        try:
            self._setup(node, rate, loop, topics, dict(remaps or {}), namespace, start_offset, clock_hz,
                        qos_overrides or {})
        except BaseException:
            if not isinstance(bag, BagReader):
                self.bag.close()
            raise

    def _setup(self, node: Node, rate: float, loop: bool, topics: Collection[str], remaps: dict[str, str],
               namespace: str, start_offset: float, clock_hz: float, overrides: Mapping[str, QoSProfile]) -> None:
        self._node = node
        self._rate = rate
        self._loop = loop
        self._start_ns = self.bag.start_ns + round(start_offset * _NS_PER_S)
        self._clock_period = 1.0 / clock_hz if clock_hz > 0 else 0.0
        chosen = set(self.bag.select(topics, 'topics'))
        targets = dict(zip(self.bag.select(list(remaps), 'remaps'), remaps.values()))
        self._selected = [t for t in self.bag.topics if not chosen or t in chosen]
        # Output names are absolute: a topic stored as `AAA` is `/AAA` for a player in `/`, as in ros2 bag play.
        self.outputs = {topic: in_namespace(namespace, targets.get(topic, topic)) for topic in self._selected}
        self.clock_topic = in_namespace(namespace, '/clock')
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
            self.publishers[topic] = _publisher(node, classes[topic], output, profile, f'topic {topic}')
        self._clock: Publisher | None = None
        self._tick = 1
        self._on_clock: Callable[[int], None] | None = None
        if clock_hz > 0:
            self._clock = _publisher(node, Clock, self.clock_topic, QoSProfile(
                depth=1, reliability=ReliabilityPolicy.RELIABLE), '/clock')

    @property
    def start_ns(self) -> int:
        """The bag time (ns) playback starts at: the first stored message plus the start offset."""
        return self._start_ns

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
            if self._on_clock is not None:
                self._on_clock(stamp)

    def wait_for_acknowledgements(self, *, timeout: float) -> bool:
        """Wait until every reliable subscriber acknowledged every message; False after `timeout` s.

        Call it before closing, or the last messages may be lost when the process exits.
        """
        deadline = time.monotonic() + timeout
        publishers = list(self.publishers.values())
        return all(pub.wait_for_all_acked(Duration(seconds=max(0.0, deadline - time.monotonic())))
                   for pub in publishers)

    def _wait_until(self, target: float, stamp: int, origin: float, should_stop: Callable[[], bool]) -> bool:
        """Sleep until monotonic time `target` (bag time `stamp`), ticking /clock; False when asked to stop.

        Tick k falls at `origin + k / clock_hz` and carries the bag time of that instant; a tick
        that falls on a message is left out (the message's own /clock stands for it), and ticks
        missed while the process was not running are skipped, not caught up.
        """
        while True:
            if should_stop():
                return False
            now = self._now()
            if now >= target:
                self._tick = max(self._tick, self._ticks_through(target - origin))
                return True
            wake = min(target, now + _MAX_SLEEP)
            offset = self._tick * self._clock_period
            if self._clock is not None and origin + offset < target - _SAME_INSTANT:
                if origin + offset <= now:
                    self._publish_clock(min(self._start_ns + round(offset * self._rate * _NS_PER_S), stamp))
                    self._tick = max(self._tick + 1, self._ticks_through(now - origin))
                    continue
                wake = min(wake, origin + offset)
            self._sleep(wake - now)

    def _ticks_through(self, elapsed: float) -> int:
        """The index of the first /clock tick after `elapsed` s of playback (one within 1 us of it counts as passed)."""
        if self._clock is None:
            return 1
        return math.floor((elapsed + _SAME_INSTANT) / self._clock_period) + 1

    def play(self, *, on_message: Callable[[PlayedMessage], None] | None = None,
             should_stop: Callable[[], bool] | None = None,
             before_message: Callable[[BagMessage], None] | None = None,
             on_clock: Callable[[int], None] | None = None) -> PlayStats:
        """Publish the selected messages (again and again with `loop`) until done or `should_stop()`.

        `before_message` runs when a message is due, before it is published; the time it takes
        pauses the playback (the later messages keep their recorded spacing). `on_clock` gets the
        bag time (ns) of every /clock published.
        Raises BagError naming the file if the bag is damaged, after publishing what came before.
        """
        context = self._node.context

        def stop() -> bool:
            return not context.ok() or (should_stop is not None and should_stop())

        self._on_clock = on_clock
        try:
            return self._play(stop, on_message, before_message)
        finally:
            self._on_clock = None

    def _play(self, stop: Callable[[], bool], on_message: Callable[[PlayedMessage], None] | None,
              before_message: Callable[[BagMessage], None] | None) -> PlayStats:
        published, passes, worst, total = 0, 0, 0.0, 0.0
        stopped = False
        while not stopped:
            origin = self._now()
            self._tick = 1
            passes += 1
            for message in self.bag.messages(self._selected, start_ns=self._start_ns):
                target = origin + (message.timestamp - self._start_ns) / _NS_PER_S / self._rate
                if not self._wait_until(target, message.timestamp, origin, stop):
                    stopped = True
                    break
                if before_message is not None:
                    paused = self._now()
                    before_message(message)
                    shift = self._now() - paused
                    origin, target = origin + shift, target + shift
                self._publish_clock(message.timestamp)
                self.publishers[message.topic].publish(message.data)
                lateness = self._now() - target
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
