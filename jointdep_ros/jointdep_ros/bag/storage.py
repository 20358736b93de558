"""One storage file of a bag (MCAP or sqlite3), read on its own: its channels, counts, time range and messages.

rosbags' storage readers do the reading. Nothing here looks at metadata.yaml: what a file holds is
taken from the file. An MCAP file that rosbags cannot open (lost footer, cut copy) is scanned
record by record instead (`salvage.py`), so its readable messages are still delivered.
"""

from __future__ import annotations

import shutil
import struct
import tempfile
from collections.abc import Collection, Iterator
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Any

import apsw
from backports import zstd
from rosbags.interfaces import Connection, ConnectionExtRosbag2, Qos
from rosbags.rosbag2 import ReaderError
from rosbags.rosbag2.storage_mcap import McapReader
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Reader

from .errors import BagError
from .metadata import Compression
from .salvage import MCAP_MAGIC, SalvageScan, salvaged_messages, scan_mcap

__all__ = ['READ_ERRORS', 'StorageFile', 'StorageKind', 'StoredChannel']

# What rosbags raises on a damaged storage file besides its ReaderError (it parses bytes directly).
READ_ERRORS = (ReaderError, apsw.Error, OSError, struct.error, ValueError, KeyError, IndexError, TypeError,
               zstd.ZstdError)


class StorageKind(Enum):
    """The rosbag2 storage plugins this reader knows, by their storage_identifier."""

    MCAP = 'mcap'
    SQLITE3 = 'sqlite3'

    @classmethod
    def of(cls, identifier: str, where: Path) -> StorageKind:
        """The plugin named `identifier`; BagError naming `where` for any other."""
        try:
            return cls(identifier)
        except ValueError:
            raise BagError(f'{where}: storage {identifier!r} is not supported (mcap or sqlite3)') from None

    @classmethod
    def of_file(cls, path: Path) -> StorageKind | None:
        """The plugin a storage file's suffix stands for (`.mcap`, `.db3`, also with `.zstd`), or None."""
        suffix = Path(path.stem).suffix if path.suffix == '.zstd' else path.suffix
        return {'.mcap': cls.MCAP, '.db3': cls.SQLITE3}.get(suffix)


@dataclass(frozen=True)
class StoredChannel:
    """A topic as one storage file holds it: id in the file, name, type, format, count, QoS, definition."""

    id: int
    topic: str
    msgtype: str
    encoding: str
    count: int
    offered_qos: tuple[Qos, ...]
    msgdef: str


def _channel(connection: Connection) -> StoredChannel:
    ext = connection.ext
    encoding, offered = ('cdr', ()) if not isinstance(ext, ConnectionExtRosbag2) else (
        ext.serialization_format, tuple(ext.offered_qos_profiles))
    return StoredChannel(connection.id, connection.topic, connection.msgtype, encoding, connection.msgcount,
                         offered, connection.msgdef.data)


class StorageFile:
    """A storage file opened for reading (see the module docstring).

    `count`, `start_ns` and `end_ns` are what the file's own index says (MCAP summary, sqlite3
    query) or, for a salvaged MCAP file, what the record scan found before the damage; `problem`
    is that damage (None for a file rosbags opened). `compression` is the bag's compression_mode:
    FILE decompresses the file into a temporary folder first (`readable_path`), MESSAGE each
    message as it is read.
    """

    def __init__(self, path: Path, kind: StorageKind, *, compression: Compression = Compression.NONE) -> None:
        self.path = path
        self.kind = kind
        self.problem: BagError | None = None
        self.readable_path = path
        self._compression = compression
        self._reader: Any = None
        self._scan: SalvageScan | None = None
        self._scratch: tempfile.TemporaryDirectory[str] | None = None
        try:
            self._open(self._decompressed() if compression is Compression.FILE else path)
        except BaseException:
            self.close()
            raise

    def _decompressed(self) -> Path:
        """The file after undoing rosbag2's whole-file zstd compression (kept until close)."""
        self._scratch = tempfile.TemporaryDirectory(prefix='jointdep-bag-')
        target = Path(self._scratch.name) / (self.path.stem if self.path.suffix == '.zstd' else self.path.name)
        try:
            with self.path.open('rb') as packed, zstd.open(packed, 'rb') as source, target.open('wb') as out:
                shutil.copyfileobj(source, out)
        except (OSError, zstd.ZstdError) as exc:
            raise BagError(f'{self.path}: cannot undo the zstd file compression: {exc}') from exc
        return target

    def _open(self, path: Path) -> None:
        self.readable_path = path
        reader = McapReader(path) if self.kind is StorageKind.MCAP else Sqlite3Reader(path)
        try:
            reader.open()
        except READ_ERRORS as exc:
            if self.kind is not StorageKind.MCAP or not _has_mcap_magic(path):
                raise BagError(f'{self.path}: {exc}') from exc
            self._scan = scan_mcap(path)
            self.problem = self._scan.problem or BagError(
                f'{self.path}: rosbags cannot open it ({exc}); its records were read one by one')
            self.channels = {cid: StoredChannel(cid, ch.topic, ch.msgtype, 'cdr', self._scan.counts.get(cid, 0),
                                                ch.offered_qos, ch.msgdef)
                             for cid, ch in self._scan.channels.items()}
            self.count = sum(self._scan.counts.values())
            self.start_ns, self.end_ns = self._scan.start_ns, self._scan.end_ns
            return
        self._reader = reader
        self.channels = {c.id: _channel(c) for c in reader.connections}
        self.count = reader.metadata.message_count
        self.start_ns = reader.metadata.start_time if self.count else 0
        self.end_ns = reader.metadata.end_time - 1 if self.count else 0

    @property
    def salvaged(self) -> bool:
        """True when rosbags could not open the file and its records were scanned one by one instead."""
        return self._scan is not None

    def messages(self, channel_ids: Collection[int], start_ns: int | None = None) -> Iterator[tuple[int, int, bytes]]:
        """(channel id, timestamp, CDR bytes) of the chosen channels in time order, from `start_ns` on.

        Raises BagError naming the file where it is damaged, after the messages before the damage.
        """
        wanted = set(channel_ids)
        if not wanted:
            return
        if self._scan is not None:
            for channel_id, timestamp, data in salvaged_messages(self._scan, wanted, start_ns):
                yield channel_id, timestamp, self._unpack(data, timestamp)
            if self._scan.problem is not None:
                raise self._scan.problem
            return
        if self._reader is None:
            raise BagError(f'{self.path}: the storage file was closed')
        connections = [c for c in self._reader.connections if c.id in wanted]
        try:
            for connection, timestamp, data in self._reader.messages(connections, start_ns):
                yield connection.id, timestamp, self._unpack(data, timestamp)
        except READ_ERRORS as exc:
            raise BagError(f'{self.path}: damaged storage ({type(exc).__name__}: {exc})') from exc

    def _unpack(self, data: bytes | memoryview, timestamp: int) -> bytes:
        if self._compression is not Compression.MESSAGE:
            return bytes(data)
        try:
            return zstd.decompress(data)
        except zstd.ZstdError as exc:
            raise BagError(f'{self.path}: message at {timestamp}: cannot undo its zstd compression: {exc}') from exc

    def close(self) -> None:
        """Release the file (and the decompressed copy); idempotent."""
        reader, self._reader = self._reader, None
        if reader is not None:
            reader.close()
        scratch, self._scratch = self._scratch, None
        if scratch is not None:
            scratch.cleanup()


def _has_mcap_magic(path: Path) -> bool:
    try:
        with path.open('rb') as handle:
            return handle.read(len(MCAP_MAGIC)) == MCAP_MAGIC
    except OSError:
        return False
