"""Opening a rosbag2 bag for playback or inspection: the storage files decide, the metadata is compared.

Reads what `ros2 bag record` writes (sqlite3 or MCAP, metadata versions 1-9, split into several
files, whole-file or per-message zstd) and what we write. Each storage file is opened on its own
(`storage.py`); topics are paired across files and with metadata.yaml by name and type only, so
an offered-QoS text spelled differently (Foxy) loses nothing. Counts, start and end are those of
the stored messages; where metadata.yaml says otherwise, `disagreements` lists it. A damaged MCAP
file is read up to the damage, then the damage is raised.
"""

from __future__ import annotations

import heapq
from collections.abc import Collection, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

from rosbags.interfaces import Qos

from .compare import Disagreement, StoredFacts, StoredTopic, compare
from .errors import BagError
from .metadata import BagMetadata, Compression, read_metadata
from .storage import StorageFile, StorageKind, StoredChannel

__all__ = ['BagMessage', 'BagReader', 'BagTopic', 'absolute_topic']

_SERIALIZATION = 'cdr'


@dataclass(frozen=True)
class BagTopic:
    """A recorded topic: name as stored, type, stored message count, offered QoS profiles, definition."""

    name: str
    msgtype: str
    count: int
    offered_qos: tuple[Qos, ...]
    msgdef: str


@dataclass(frozen=True)
class BagMessage:
    """One serialized (CDR) message with its recorded topic (as stored), type and timestamp (ns)."""

    topic: str
    msgtype: str
    timestamp: int
    data: bytes


def absolute_topic(name: str) -> str:
    """A topic name as a node in `/` resolves it (`chatter` -> `/chatter`); bags may store either form."""
    return name if name.startswith('/') else f'/{name}'


def _check_cdr(path: Path, topic: str, fmt: str) -> None:
    if fmt != _SERIALIZATION:
        raise BagError(f'{path}: topic {topic}: serialization format {fmt!r} is not supported (only cdr)')


class BagReader:
    """A bag opened for reading: its topics, time range and messages in time order.

    `path` is a bag directory (with metadata.yaml) or a single `.mcap`/`.db3` storage file.
    `metadata` is the parsed metadata.yaml (None for a storage file alone), `custom_data` its
    key/value mapping. `problem` is the damage found when opening or None; `messages()` raises
    it after the readable messages. `disagreements` lists where metadata.yaml and the storage
    files differ (the storage files are used).
    """

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        if not self.path.exists():
            raise BagError(f'{self.path}: no such bag (neither a bag directory nor a storage file)')
        self.metadata: BagMetadata | None = None
        self._files: list[StorageFile] = []
        try:
            self._open()
        except BaseException:
            self.close()
            raise

    def _open(self) -> None:
        compression = Compression.NONE
        if self.path.is_dir():
            self.metadata = read_metadata(self.path)
            kind = StorageKind.of(self.metadata.storage, self.metadata.path)
            self.files = list(self.metadata.files)
            compression = self.metadata.compression
            if missing := [f.name for f in self.files if not f.is_file()]:
                raise BagError(f'{self.path}: storage files named in metadata.yaml are missing: {", ".join(missing)}')
            for listed in self.metadata.topics:
                _check_cdr(self.path, listed.name, listed.serialization_format)
        else:
            found = StorageKind.of_file(self.path)
            if found is None:
                raise BagError(f'{self.path}: not a rosbag2 storage file (.mcap or .db3) nor a bag directory')
            kind = found
            self.files = [self.path]
            compression = Compression.FILE if self.path.suffix == '.zstd' else Compression.NONE
        self.storage = kind.value
        for file in self.files:
            try:
                self._files.append(StorageFile(file, kind, compression=compression))
            except BagError as exc:
                raise BagError(f'{self.path}: cannot read the bag: {exc}') from exc
        problems = [f.problem for f in self._files if f.problem is not None]
        self.problem: BagError | None = problems[0] if problems else None
        self._pair()
        if self.problem is not None and not self.topics:
            raise BagError(f'{self.path}: not a bag: not one topic in it can be read ({self.problem})')
        self.disagreements: list[Disagreement] = (
            compare(self.metadata, self.stored_facts()) if self.metadata is not None else [])

    @property
    def version(self) -> int | None:
        """The metadata version (None for a storage file read alone)."""
        return self.metadata.version if self.metadata is not None else None

    @property
    def custom_data(self) -> dict[str, str]:
        """The metadata's custom_data (empty for a storage file alone or before version 6)."""
        return dict(self.metadata.custom_data) if self.metadata is not None else {}

    def _pair(self) -> None:
        """Topics by stored name over every file; the metadata's offered QoS where it lists the same type."""
        first: dict[str, StoredChannel] = {}
        counts: dict[str, int] = {}
        self._channels: list[dict[int, str]] = []
        for file in self._files:
            ids: dict[int, str] = {}
            for channel in file.channels.values():
                _check_cdr(file.path, channel.topic, channel.encoding)
                known = first.setdefault(channel.topic, channel)
                if known.msgtype != channel.msgtype:
                    raise BagError(f'{self.path}: topic {channel.topic} is stored as {known.msgtype} and as '
                                   f'{channel.msgtype} (in {file.path.name}); one topic needs one type')
                counts[channel.topic] = counts.get(channel.topic, 0) + channel.count
                ids[channel.id] = channel.topic
            self._channels.append(ids)
        listed = {(t.name, t.msgtype): t for t in self.metadata.topics} if self.metadata is not None else {}
        self.topics: dict[str, BagTopic] = {}
        self._stored_qos: dict[str, tuple[Qos, ...]] = {}
        for name in sorted(first):
            channel = first[name]
            meta = listed.get((name, channel.msgtype))
            offered = meta.offered_qos if meta is not None and meta.offered_qos else channel.offered_qos
            msgdef = next((c.msgdef for f in self._files for c in f.channels.values()
                           if c.topic == name and c.msgdef), '')
            self.topics[name] = BagTopic(name, channel.msgtype, counts[name], offered, msgdef)
            self._stored_qos[name] = channel.offered_qos

    def stored_facts(self) -> StoredFacts:
        """What the storage files' own indexes say they hold, for comparing with the metadata."""
        topics = tuple(StoredTopic(t.name, t.msgtype, t.count, self._stored_qos[t.name]) for t in self.topics.values())
        return StoredFacts(self.message_count, self.start_ns, self.end_ns, topics,
                           {f.path.name: (f.count, f.start_ns) for f in self._files})

    @property
    def message_count(self) -> int:
        """Messages the storage files hold (for a damaged file: the readable ones)."""
        return sum(f.count for f in self._files)

    @property
    def start_ns(self) -> int:
        """Timestamp of the first stored message (0 for an empty bag)."""
        return min((f.start_ns for f in self._files if f.count), default=0)

    @property
    def end_ns(self) -> int:
        """Timestamp of the last stored message (0 for an empty bag)."""
        return max((f.end_ns for f in self._files if f.count), default=0)

    @property
    def storage_files(self) -> list[StorageFile]:
        """The opened storage files, in the order of the metadata."""
        return list(self._files)

    def find(self, name: str) -> str | None:
        """The stored name of topic `name`, given as stored or with/without the leading slash; None if absent."""
        if name in self.topics:
            return name
        wanted = absolute_topic(name)
        return next((stored for stored in self.topics if absolute_topic(stored) == wanted), None)

    def select(self, names: Collection[str], what: str = 'topics') -> list[str]:
        """The stored names of `names`; BagError listing the ones the bag lacks and the topics it has."""
        found = {name: self.find(name) for name in names}
        if unknown := [name for name, stored in found.items() if stored is None]:
            raise BagError(f'{self.path}: {what}: {", ".join(unknown)} not in the bag; it has '
                           f'{", ".join(self.topics) or "no topics"}')
        return [stored for stored in found.values() if stored is not None]

    def messages(self, topics: Collection[str] | None = None, *,
                 start_ns: int | None = None) -> Iterator[BagMessage]:
        """Messages of `topics` (all when None; names in either form) at or after `start_ns`, in time order.

        Split files are merged by timestamp. Raises BagError naming the file when the bag turns
        out damaged, after the messages before the damage.
        """
        if not self._files and self.files:
            raise BagError(f'{self.path}: the bag was closed')
        wanted = set(self.topics) if topics is None else {s for n in topics if (s := self.find(n)) is not None}
        streams = []
        for file, ids in zip(self._files, self._channels):
            chosen = {cid: name for cid, name in ids.items() if name in wanted}
            if chosen:
                streams.append(self._stream(file, chosen, start_ns))
        yield from heapq.merge(*streams, key=lambda message: message.timestamp)

    def _stream(self, file: StorageFile, chosen: dict[int, str], start_ns: int | None) -> Iterator[BagMessage]:
        for channel_id, timestamp, data in file.messages(chosen, start_ns):
            name = chosen[channel_id]
            yield BagMessage(name, self.topics[name].msgtype, timestamp, data)

    def close(self) -> None:
        """Release the storage files; idempotent."""
        files, self._files = self._files, []
        for file in files:
            file.close()

    def __enter__(self) -> BagReader:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self.close()
