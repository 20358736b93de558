"""Opening a rosbag2 bag for playback or inspection, with errors that name the file and the problem.

Reads what `ros2 bag record` writes (sqlite3 or MCAP, metadata versions 1-9) and what we write,
through rosbags. A bag whose MCAP file lost its end (truncated copy, killed recorder) is opened in
salvage mode: the readable messages are delivered, then the damage is raised.
"""

from __future__ import annotations

import struct
from collections.abc import Collection, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

import apsw
import yaml
from rosbags.interfaces import Connection, ConnectionExtRosbag2, Qos
from rosbags.rosbag2 import Reader, ReaderError

from .errors import BagError
from .salvage import MCAP_MAGIC, SalvageScan, salvaged_messages, scan_mcap

__all__ = ['BagMessage', 'BagReader', 'BagTopic', 'absolute_topic']

# What rosbags raises on a damaged storage file besides its ReaderError (it parses bytes directly).
_READ_ERRORS = (ReaderError, apsw.Error, OSError, struct.error, ValueError, KeyError, IndexError, TypeError)


@dataclass(frozen=True)
class BagTopic:
    """A recorded topic: name, type, message count and the QoS profiles its publishers offered."""

    name: str
    msgtype: str
    count: int
    offered_qos: tuple[Qos, ...]
    msgdef: str


@dataclass(frozen=True)
class BagMessage:
    """One serialized (CDR) message with its recorded topic, type and timestamp (ns)."""

    topic: str
    msgtype: str
    timestamp: int
    data: bytes


def absolute_topic(name: str) -> str:
    """A topic name as bags store it: absolute (`chatter` -> `/chatter`, as for a node in `/`)."""
    return name if name.startswith('/') else f'/{name}'


def _metadata(path: Path) -> dict[str, object]:
    """The `rosbag2_bagfile_information` mapping of a bag directory's metadata.yaml."""
    metapath = path / 'metadata.yaml'
    if not metapath.is_file():
        storage = sorted(p.name for p in path.iterdir() if p.suffix in ('.mcap', '.db3'))
        hint = f'; to read a storage file alone, pass it: {path / storage[0]}' if storage else ''
        raise BagError(f'{metapath}: metadata.yaml is missing, {path} is not a rosbag2 bag{hint}')
    try:
        info = yaml.safe_load(metapath.read_text(encoding='utf-8'))['rosbag2_bagfile_information']
    except (OSError, UnicodeDecodeError, yaml.YAMLError, TypeError, KeyError) as exc:
        raise BagError(f'{metapath}: not rosbag2 metadata ({exc})') from exc
    if not isinstance(info, dict):
        raise BagError(f'{metapath}: rosbag2_bagfile_information is not a mapping')
    return info


class BagReader:
    """A bag opened for reading: its topics, time range and messages in time order.

    `path` is a bag directory (with metadata.yaml) or a single `.mcap`/`.db3` storage file.
    `custom_data` is the metadata's key/value mapping (empty for a storage file alone).
    `problem` is the damage found when opening (salvage mode) or None; `messages()` raises it after
    the readable messages.
    """

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        if not self.path.exists():
            raise BagError(f'{self.path}: no such bag (neither a bag directory nor a storage file)')
        self.version: int | None = None
        self.problem: BagError | None = None
        self._reader: Reader | None = None
        self._scans: list[SalvageScan] = []
        self._closed = False
        self.custom_data: dict[str, str] = {}
        if self.path.is_dir():
            metadata = _metadata(self.path)
            version = metadata.get('version')
            self.version = version if isinstance(version, int) else None
            custom = metadata.get('custom_data')
            if isinstance(custom, dict):
                self.custom_data = {str(key): str(value) for key, value in custom.items()}
            self.storage = str(metadata.get('storage_identifier', ''))
            names = metadata.get('relative_file_paths') or []
            self.files = [self.path / Path(str(name)).name for name in names] if isinstance(names, list) else []
        else:
            self.storage = {'.mcap': 'mcap', '.db3': 'sqlite3'}.get(self.path.suffix, '')
            self.files = [self.path]
        try:
            reader = Reader(self.path)
            reader.open()
            self._reader = reader
        except _READ_ERRORS as exc:
            if not self._salvage():
                raise BagError(f'{self.path}: cannot read the bag: {exc}') from exc
        self.topics = self._topics()

    def _salvage(self) -> bool:
        """Scan damaged MCAP files; False when there is nothing to salvage (not MCAP, or no magic)."""
        files = [f for f in self.files if f.suffix == '.mcap' and f.is_file()]
        if self.storage != 'mcap' or not files:
            return False
        for file in files:
            with file.open('rb') as handle:
                if handle.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
                    return False
        self._scans = [scan_mcap(file) for file in files]
        problems = [scan.problem for scan in self._scans if scan.problem is not None]
        self.problem = problems[0] if problems else BagError(f'{self.path}: rosbags cannot open the bag')
        return True

    def _topics(self) -> dict[str, BagTopic]:
        topics: dict[str, BagTopic] = {}
        if self._reader is not None:
            for connection in self._reader.connections:
                self._add(topics, connection.topic, connection.msgtype, connection.msgcount,
                          _offered(connection), connection.msgdef.data)
        for scan in self._scans:
            for channel_id, channel in scan.channels.items():
                self._add(topics, channel.topic, channel.msgtype, scan.counts.get(channel_id, 0),
                          channel.offered_qos, channel.msgdef)
        return dict(sorted(topics.items()))

    @staticmethod
    def _add(topics: dict[str, BagTopic], name: str, msgtype: str, count: int,
             offered: tuple[Qos, ...], msgdef: str) -> None:
        if name in topics:
            known = topics[name]
            topics[name] = BagTopic(name, known.msgtype, known.count + count, known.offered_qos + offered,
                                    known.msgdef)
        else:
            topics[name] = BagTopic(name, msgtype, count, offered, msgdef)

    @property
    def message_count(self) -> int:
        """Messages in the bag (in salvage mode: the readable ones)."""
        return sum(topic.count for topic in self.topics.values())

    @property
    def start_ns(self) -> int:
        """Timestamp of the first message (0 for an empty bag)."""
        if self._reader is not None:
            return self._reader.start_time if self._reader.message_count else 0
        starts = [scan.start_ns for scan in self._scans if scan.counts]
        return min(starts, default=0)

    @property
    def end_ns(self) -> int:
        """Timestamp of the last message (0 for an empty bag)."""
        if self._reader is not None:
            return self._reader.end_time - 1 if self._reader.message_count else 0
        return max((scan.end_ns for scan in self._scans if scan.counts), default=0)

    def messages(self, topics: Collection[str] | None = None, *,
                 start_ns: int | None = None) -> Iterator[BagMessage]:
        """Messages of `topics` (all when None) at or after `start_ns`, in time order.

        Raises BagError naming the file when the bag turns out damaged, after the messages before it.
        """
        if self._closed:
            raise BagError(f'{self.path}: the bag was closed')
        wanted = set(self.topics) if topics is None else set(topics)
        if self._reader is not None:
            yield from self._read(self._reader, wanted, start_ns)
            return
        for scan in self._scans:
            channels = {cid: ch for cid, ch in scan.channels.items() if ch.topic in wanted}
            for channel_id, timestamp, data in salvaged_messages(scan, set(channels), start_ns):
                channel = channels[channel_id]
                yield BagMessage(channel.topic, channel.msgtype, timestamp, data)
            if scan.problem is not None:
                raise scan.problem

    def _read(self, reader: Reader, wanted: set[str], start_ns: int | None) -> Iterator[BagMessage]:
        connections = [c for c in reader.connections if c.topic in wanted]
        if not connections:
            return
        try:
            for connection, timestamp, data in reader.messages(connections, start=start_ns):
                yield BagMessage(connection.topic, connection.msgtype, timestamp, bytes(data))
        except _READ_ERRORS as exc:
            raise BagError(f'{self.path}: damaged storage ({type(exc).__name__}: {exc})') from exc

    def close(self) -> None:
        """Release the storage files."""
        self._closed = True
        reader, self._reader = self._reader, None
        if reader is not None:
            reader.close()

    def __enter__(self) -> BagReader:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self.close()


def _offered(connection: Connection) -> tuple[Qos, ...]:
    ext = connection.ext
    return tuple(ext.offered_qos_profiles) if isinstance(ext, ConnectionExtRosbag2) else ()
