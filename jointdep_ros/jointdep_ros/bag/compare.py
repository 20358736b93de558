"""What metadata.yaml and the storage files disagree on: counts, start, end, topics, types, offered QoS.

rosbag2 writes the metadata when a recording ends, and it can be wrong (a split bag whose
starting_time lies after its first messages) or written by an older version in another spelling
(Foxy's offered-QoS text). The storage files decide; each disagreement is reported once, with
both values.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

from rosbags.interfaces import Qos, QosTime

from .metadata import BagMetadata

__all__ = ['Disagreement', 'StoredFacts', 'StoredTopic', 'Subject', 'compare', 'format_stamp']

_NS_PER_S = 1_000_000_000
_INFINITE_SEC = 2_147_483_647  # rmw's "infinite" durations are at least this many seconds


class Subject(Enum):
    """What a disagreement is about; the value is the metadata key it names."""

    MESSAGE_COUNT = 'message_count'
    START = 'starting_time'
    END = 'end (starting_time + duration)'
    TOPIC_COUNT = 'message_count of the topic'
    TOPIC_NOT_STORED = 'topic listed but not stored'
    TOPIC_NOT_LISTED = 'topic stored but not listed'
    TOPIC_TYPE = 'type'
    QOS = 'offered_qos_profiles'
    FILE_COUNT = 'message_count of the file'
    FILE_START = 'starting_time of the file'


@dataclass(frozen=True)
class Disagreement:
    """One value metadata.yaml and the storage files differ on, both rendered as text."""

    subject: Subject
    where: str
    metadata: str
    stored: str
    note: str = ''

    def __str__(self) -> str:
        head = f'{self.where}: ' if self.where else ''
        key = {Subject.TOPIC_COUNT: 'message_count', Subject.TOPIC_NOT_STORED: 'message_count',
               Subject.TOPIC_NOT_LISTED: 'message_count', Subject.FILE_COUNT: 'message_count',
               Subject.FILE_START: 'starting_time'}.get(self.subject, self.subject.value)
        place = 'the file' if self.subject in (Subject.FILE_COUNT, Subject.FILE_START) else 'the storage files'
        note = f' ({self.note})' if self.note else ''
        return f'{head}{key}: {self.metadata} in metadata.yaml, {self.stored} in {place}{note}'


@dataclass(frozen=True)
class StoredTopic:
    """A topic as the storage files hold it: name, type, message count and offered QoS."""

    name: str
    msgtype: str
    count: int
    offered_qos: tuple[Qos, ...]


@dataclass(frozen=True)
class StoredFacts:
    """What the storage files hold: totals, time range, topics, and per file (name -> count, first stamp)."""

    count: int
    start_ns: int
    end_ns: int
    topics: tuple[StoredTopic, ...]
    files: dict[str, tuple[int, int]]


def format_stamp(ns: int) -> str:
    """A stamp in ns as `sec.nanosec`."""
    sec, nsec = divmod(ns, _NS_PER_S)
    return f'{sec}.{nsec:09d}'


def _shift(metadata_ns: int, stored_ns: int, what: str) -> str:
    earlier = metadata_ns - stored_ns
    side = 'earlier' if earlier > 0 else 'later'
    return f'{what}; {format_stamp(abs(earlier))} s {side}'


def _qos_value(value: object) -> str:
    if isinstance(value, QosTime):
        return 'infinite' if value.sec >= _INFINITE_SEC else f'{format_stamp(value.sec * _NS_PER_S + value.nsec)} s'
    name = getattr(value, 'name', None)
    return name.lower() if isinstance(name, str) else str(value)


def _qos_difference(listed: Sequence[Qos], stored: Sequence[Qos]) -> tuple[str, str] | None:
    """The differing fields of two profile lists as (metadata text, stored text); None when they are equal."""
    if tuple(listed) == tuple(stored):
        return None
    if len(listed) != len(stored):
        return (f'{len(listed)} profile(s)' if listed else 'none', f'{len(stored)} profile(s)' if stored else 'none')
    mine: list[str] = []
    theirs: list[str] = []
    for index, (a, b) in enumerate(zip(listed, stored)):
        prefix = f'#{index + 1} ' if len(listed) > 1 else ''
        for field in Qos._fields:
            left, right = getattr(a, field), getattr(b, field)
            if left != right:
                mine.append(f'{prefix}{field} {_qos_value(left)}')
                theirs.append(f'{prefix}{field} {_qos_value(right)}')
    return ', '.join(mine), ', '.join(theirs)


def _topics(metadata: BagMetadata, stored: StoredFacts) -> list[Disagreement]:
    found: list[Disagreement] = []
    by_name = {topic.name: topic for topic in stored.topics}
    for listed in metadata.topics:
        where = f'topic {listed.name}'
        topic = by_name.get(listed.name)
        if topic is None:
            found.append(Disagreement(Subject.TOPIC_NOT_STORED, f'{where} ({listed.msgtype})', str(listed.count),
                                      'none (not stored)'))
            continue
        if topic.msgtype != listed.msgtype:
            found.append(Disagreement(Subject.TOPIC_TYPE, where, listed.msgtype, topic.msgtype,
                                      'the stored type is played'))
            continue
        if topic.count != listed.count:
            found.append(Disagreement(Subject.TOPIC_COUNT, where, str(listed.count), str(topic.count)))
        if listed.qos_problem is not None:
            found.append(Disagreement(Subject.QOS, where, f'unreadable text ({listed.qos_problem})',
                                      f'{len(topic.offered_qos)} profile(s)', 'the stored ones are played'))
        elif (difference := _qos_difference(listed.offered_qos, topic.offered_qos)) is not None:
            played = "the metadata's are played" if listed.offered_qos else 'the stored ones are played'
            found.append(Disagreement(Subject.QOS, where, *difference, played))
    listed_names = {listed.name for listed in metadata.topics}
    for topic in stored.topics:
        if topic.name not in listed_names:
            found.append(Disagreement(Subject.TOPIC_NOT_LISTED, f'topic {topic.name} ({topic.msgtype})',
                                      'none (not listed)', str(topic.count)))
    return found


def _files(metadata: BagMetadata, stored: StoredFacts) -> list[Disagreement]:
    found: list[Disagreement] = []
    for entry in metadata.file_info:
        if entry.name not in stored.files:
            continue
        count, start = stored.files[entry.name]
        if count != entry.count:
            found.append(Disagreement(Subject.FILE_COUNT, f'file {entry.name}', str(entry.count), str(count)))
        elif count and start != entry.start_ns:
            found.append(Disagreement(Subject.FILE_START, f'file {entry.name}', format_stamp(entry.start_ns),
                                      format_stamp(start), _shift(entry.start_ns, start, 'its first message')))
    return found


def compare(metadata: BagMetadata, stored: StoredFacts) -> list[Disagreement]:
    """Every disagreement between the metadata and what the storage files hold, totals first."""
    found: list[Disagreement] = []
    if metadata.count != stored.count:
        found.append(Disagreement(Subject.MESSAGE_COUNT, '', str(metadata.count), str(stored.count)))
    if metadata.count and stored.count:
        if metadata.start_ns != stored.start_ns:
            found.append(Disagreement(Subject.START, '', format_stamp(metadata.start_ns),
                                      format_stamp(stored.start_ns),
                                      _shift(metadata.start_ns, stored.start_ns, 'the first message')))
        if metadata.end_ns != stored.end_ns:
            found.append(Disagreement(Subject.END, '', format_stamp(metadata.end_ns), format_stamp(stored.end_ns),
                                      _shift(metadata.end_ns, stored.end_ns, 'the last message')))
    return found + _topics(metadata, stored) + _files(metadata, stored)
