"""A bag's summary as `ros2 bag info` prints it: files, size, duration, start/end, topics with counts.

The per-topic rate needs each topic's first and last timestamps, so the messages are scanned once;
that scan also finds damage the metadata does not show. Counts, start and end are those of the
messages read; where metadata.yaml says otherwise, the summary lists both values.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from rosbags.interfaces import QosDurability, QosReliability

from .compare import Disagreement
from .errors import BagError
from .reader import BagReader

__all__ = ['BagSummary', 'TopicSummary', 'format_summary', 'summarize']

_NS_PER_S = 1_000_000_000


@dataclass(frozen=True)
class TopicSummary:
    """One topic: type, messages, first/last stamps (ns), mean rate (Hz, None below 2 messages), QoS."""

    name: str
    msgtype: str
    count: int
    first_ns: int
    last_ns: int
    rate_hz: float | None
    reliability: str
    durability: str


@dataclass(frozen=True)
class BagSummary:
    """The whole bag; `problem` is the damage found while reading, `disagreements` where metadata.yaml differs."""

    path: Path
    files: list[Path]
    size_bytes: int
    storage: str
    version: int | None
    start_ns: int
    end_ns: int
    message_count: int
    topics: list[TopicSummary]
    problem: str | None
    disagreements: list[Disagreement]

    @property
    def duration(self) -> float:
        """Seconds from the first to the last message."""
        return (self.end_ns - self.start_ns) / _NS_PER_S


def _policy(values: set[str]) -> str:
    return values.pop() if len(values) == 1 else ('mixed' if values else 'unknown')


def summarize(path: Path | str) -> BagSummary:
    """Read the bag once and summarize it; damage is reported in `problem`, not raised."""
    with BagReader(path) as bag:
        counts: dict[str, int] = {}
        first: dict[str, int] = {}
        last: dict[str, int] = {}
        problem = None
        try:
            for message in bag.messages():
                counts[message.topic] = counts.get(message.topic, 0) + 1
                first[message.topic] = min(first.get(message.topic, message.timestamp), message.timestamp)
                last[message.topic] = max(last.get(message.topic, 0), message.timestamp)
        except BagError as exc:
            problem = str(exc)
        topics = []
        for name, topic in bag.topics.items():
            count = counts.get(name, 0)
            span = (last[name] - first[name]) / _NS_PER_S if count else 0.0
            topics.append(TopicSummary(
                name, topic.msgtype, count, first.get(name, 0), last.get(name, 0),
                (count - 1) / span if count > 1 and span > 0 else None,
                _policy({q.reliability.name.lower() for q in topic.offered_qos
                         if q.reliability in (QosReliability.RELIABLE, QosReliability.BEST_EFFORT)}),
                _policy({q.durability.name.lower() for q in topic.offered_qos
                         if q.durability in (QosDurability.VOLATILE, QosDurability.TRANSIENT_LOCAL)})))
        stamps = [t.first_ns for t in topics if t.count] + [t.last_ns for t in topics if t.count]
        files = [f for f in bag.files if f.is_file()]
        return BagSummary(
            bag.path, files, sum(f.stat().st_size for f in files), bag.storage, bag.version,
            min(stamps, default=0), max(stamps, default=0), sum(counts.values()), topics, problem,
            list(bag.disagreements))


def _size(size: int) -> str:
    value = float(size)
    for unit in ('B', 'KiB', 'MiB', 'GiB'):
        if value < 1024 or unit == 'GiB':
            return f'{value:.0f} {unit}' if unit == 'B' else f'{value:.1f} {unit}'
        value /= 1024
    return f'{value:.1f} GiB'


def _stamp(ns: int) -> str:
    sec, nsec = divmod(ns, _NS_PER_S)
    return f'{time.strftime("%b %d %Y %H:%M:%S", time.localtime(sec))}.{nsec:09d} ({sec}.{nsec:09d})'


def format_summary(summary: BagSummary, *, findings: bool = True) -> str:
    """The summary as aligned text lines, in the layout of `ros2 bag info`.

    With `findings`, then the metadata's disagreements and the damage (`verify` reports its own).
    """
    lines = [
        f'Files:             {", ".join(f.name for f in summary.files)}',
        f'Bag size:          {_size(summary.size_bytes)}',
        f'Storage id:        {summary.storage or "unknown"}',
        f'Metadata version:  {summary.version if summary.version is not None else "none (storage file)"}',
        f'Duration:          {summary.duration:.9f}s',
        f'Start:             {_stamp(summary.start_ns)}',
        f'End:               {_stamp(summary.end_ns)}',
        f'Messages:          {summary.message_count}',
    ]
    width = max((len(t.name) for t in summary.topics), default=0)
    type_width = max((len(t.msgtype) for t in summary.topics), default=0)
    for index, topic in enumerate(summary.topics):
        rate = f'{topic.rate_hz:.2f} Hz' if topic.rate_hz is not None else '-'
        head = 'Topic information: ' if index == 0 else ' ' * 19
        lines.append(f'{head}Topic: {topic.name:<{width}} | Type: {topic.msgtype:<{type_width}} | '
                     f'Count: {topic.count} | Rate: {rate} | QoS: {topic.reliability}, {topic.durability}')
    if not summary.topics:
        lines.append('Topic information: (no topics)')
    if not findings:
        return '\n'.join(lines)
    for index, disagreement in enumerate(summary.disagreements):
        lines.append(f'{"Metadata differs:  " if index == 0 else " " * 19}{disagreement}')
    if summary.problem:
        lines.append(f'Damaged:           {summary.problem}')
    return '\n'.join(lines)
