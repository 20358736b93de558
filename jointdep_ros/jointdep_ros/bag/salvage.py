"""What is left of a damaged MCAP file: every record up to the first broken one, and where it broke.

rosbags refuses an MCAP file without its footer (a recording that was killed, a copy cut short).
This scanner walks the data section record by record instead, also into a chunk whose end is
missing when the chunk is uncompressed, so the messages before the damage can still be played.
"""

from __future__ import annotations

import os
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

import lz4.frame
from backports import zstd
from rosbags.interfaces import Qos

from .errors import BagError
from .qos import parse_offered_qos

__all__ = ['MCAP_MAGIC', 'SalvagedChannel', 'SalvageScan', 'salvaged_messages', 'scan_mcap']

MCAP_MAGIC = b'\x89MCAP0\r\n'
_SCHEMA, _CHANNEL, _MESSAGE, _CHUNK, _FOOTER, _DATA_END = 0x03, 0x04, 0x05, 0x06, 0x02, 0x0F
_RECORD_HEADER = struct.Struct('<BQ')
_CHUNK_HEADER = struct.Struct('<QQQI')
_MESSAGE_HEADER = struct.Struct('<HIQQ')


@dataclass(frozen=True)
class SalvagedChannel:
    """A channel record: topic, type, embedded definition and recorded QoS."""

    id: int
    topic: str
    msgtype: str
    msgdef: str
    offered_qos: tuple[Qos, ...]


@dataclass
class SalvageScan:
    """The channels, per-channel counts and time range found before the damage, and the damage."""

    path: Path
    channels: dict[int, SalvagedChannel] = field(default_factory=dict)
    counts: dict[int, int] = field(default_factory=dict)
    start_ns: int = 0
    end_ns: int = 0
    problem: BagError | None = None


class _Reader:
    """Little-endian fields from a bytes buffer; running out of bytes is a struct.error."""

    def __init__(self, data: bytes) -> None:
        self.data = data
        self.pos = 0

    def unpack(self, layout: struct.Struct) -> tuple[int, ...]:
        values = layout.unpack_from(self.data, self.pos)
        self.pos += layout.size
        return values

    def uint(self, size: int) -> int:
        if self.pos + size > len(self.data):
            raise struct.error(f'{size}-byte integer beyond the record end')
        value = int.from_bytes(self.data[self.pos:self.pos + size], 'little')
        self.pos += size
        return value

    def raw(self, size: int) -> bytes:
        if self.pos + size > len(self.data):
            raise struct.error(f'{size}-byte field beyond the record end')
        value = self.data[self.pos:self.pos + size]
        self.pos += size
        return value

    def string(self) -> str:
        return self.raw(self.uint(4)).decode('utf-8')


def _decompress(compression: str, data: bytes, size: int) -> bytes:
    if compression == '':
        return data
    if compression == 'zstd':
        return zstd.decompress(data)
    if compression == 'lz4':
        return bytes(lz4.frame.decompress(data))
    raise ValueError(f'unknown chunk compression {compression!r}')


def _inner_records(data: bytes, base: int, path: Path, complete: bool) -> Iterator[tuple[int, bytes, int, int]]:
    """Records inside a chunk's record area (`base`: its file offset); the last field is `base`."""
    pos = 0
    while pos + _RECORD_HEADER.size <= len(data):
        opcode, length = _RECORD_HEADER.unpack_from(data, pos)
        start = pos + _RECORD_HEADER.size
        if start + length > len(data):
            break
        yield opcode, data[start:start + length], base + pos, base
        pos = start + length
    if not complete:
        raise BagError(f'{path}: truncated inside the chunk at byte {base + pos}: the file ends before the '
                       'chunk does (the records before it were read)')
    if pos < len(data):
        raise BagError(f'{path}: corrupt record inside the chunk at byte {base + pos}')


def _records(path: Path, handle: BinaryIO) -> Iterator[tuple[int, bytes, int, int]]:
    """Data-section records with their file offset and their chunk's offset (-1 outside chunks).

    Raises BagError where the file is damaged, after yielding every record before the damage.
    """
    if handle.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
        raise BagError(f'{path}: not an MCAP file (bad magic at byte 0)')
    size = os.fstat(handle.fileno()).st_size
    while True:
        offset = handle.tell()
        header = handle.read(_RECORD_HEADER.size)
        if not header:
            raise BagError(f'{path}: the file ends at byte {offset} without the MCAP summary and footer '
                           '(truncated, or the recorder was killed)')
        if len(header) < _RECORD_HEADER.size:
            raise BagError(f'{path}: truncated at byte {offset}: incomplete record header')
        opcode, length = _RECORD_HEADER.unpack(header)
        body = handle.read(min(length, size - handle.tell()))   # a garbage length is no reason to read more
        if len(body) == length and opcode == _FOOTER:
            return
        if len(body) == length and opcode == _DATA_END:
            _check_summary(path, handle)
            return
        if opcode == _CHUNK:
            yield from _chunk_records(path, body, offset, complete=len(body) == length)
        elif len(body) < length:
            raise BagError(f'{path}: truncated at byte {offset}: record 0x{opcode:02x} needs {length} bytes, '
                           f'{len(body)} left')
        else:
            yield opcode, body, offset, -1


def _check_summary(path: Path, handle: BinaryIO) -> None:
    """Walk the summary section after the data; raise BagError if it is cut before the footer."""
    while True:
        offset = handle.tell()
        header = handle.read(_RECORD_HEADER.size)
        if len(header) == _RECORD_HEADER.size:
            opcode, length = _RECORD_HEADER.unpack(header)
            if len(handle.read(length)) == length:
                if opcode == _FOOTER:
                    return
                continue
        raise BagError(f'{path}: truncated at byte {offset} in the summary section, after the last message '
                       '(every message is readable)')


def _chunk_records(path: Path, body: bytes, offset: int, complete: bool) -> Iterator[tuple[int, bytes, int, int]]:
    reader = _Reader(body)
    try:
        _, _, size, crc = reader.unpack(_CHUNK_HEADER)
        compression = reader.string()
        length = reader.uint(8)
    except (struct.error, UnicodeDecodeError):
        raise BagError(f'{path}: truncated or corrupt chunk header at byte {offset}') from None
    records = body[reader.pos:reader.pos + length]
    base = offset + _RECORD_HEADER.size + reader.pos
    if len(records) < length:
        if compression:
            raise BagError(f'{path}: truncated inside the {compression} chunk at byte {offset}: '
                           'a partial compressed chunk cannot be read')
        yield from _inner_records(records, base, path, complete=False)
        return
    try:
        data = _decompress(compression, records, size)
    except (ValueError, RuntimeError, zstd.ZstdError) as exc:
        raise BagError(f'{path}: corrupt chunk at byte {offset}: {exc}') from exc
    if len(data) != size or (crc and zlib.crc32(data) != crc):
        raise BagError(f'{path}: corrupt chunk at byte {offset}: size or checksum mismatch')
    yield from _inner_records(data, base, path, complete=complete)


def _channel(path: Path, body: bytes, offset: int, schemas: dict[int, tuple[str, str]]) -> SalvagedChannel:
    reader = _Reader(body)
    try:
        channel_id, schema_id = reader.uint(2), reader.uint(2)
        topic, _encoding = reader.string(), reader.string()
        end = reader.uint(4) + reader.pos
        metadata: dict[str, str] = {}
        while reader.pos < end:
            key = reader.string()
            metadata[key] = reader.string()
    except (struct.error, UnicodeDecodeError):
        raise BagError(f'{path}: corrupt channel record at byte {offset}') from None
    name, definition = schemas.get(schema_id, ('', ''))
    try:
        offered = parse_offered_qos(metadata.get('offered_qos_profiles', ''))
    except BagError as exc:
        raise BagError(f'{path}: channel {topic!r} at byte {offset}: {exc}') from exc
    return SalvagedChannel(channel_id, topic, name, definition, tuple(offered))


def _message_header(path: Path, body: bytes, offset: int) -> tuple[int, int]:
    """Channel id and log time of a message record."""
    if len(body) < _MESSAGE_HEADER.size:
        raise BagError(f'{path}: corrupt message record at byte {offset}')
    channel_id, _, log_time, _ = _MESSAGE_HEADER.unpack_from(body)
    return channel_id, log_time


def scan_mcap(path: Path) -> SalvageScan:
    """Channels, counts and times of the readable part of an MCAP file, and the damage found."""
    scan = SalvageScan(path)
    schemas: dict[int, tuple[str, str]] = {}
    times: list[int] = []
    with path.open('rb') as handle:
        try:
            for opcode, body, offset, _ in _records(path, handle):
                if opcode == _SCHEMA:
                    reader = _Reader(body)
                    try:
                        schema_id, name = reader.uint(2), reader.string()
                        reader.string()
                        schemas[schema_id] = (name, reader.raw(reader.uint(4)).decode('utf-8'))
                    except (struct.error, UnicodeDecodeError):
                        raise BagError(f'{path}: corrupt schema record at byte {offset}') from None
                elif opcode == _CHANNEL:
                    channel = _channel(path, body, offset, schemas)
                    scan.channels.setdefault(channel.id, channel)
                elif opcode == _MESSAGE:
                    channel_id, log_time = _message_header(path, body, offset)
                    if channel_id in scan.channels:
                        scan.counts[channel_id] = scan.counts.get(channel_id, 0) + 1
                        times.append(log_time)
        except BagError as exc:
            scan.problem = exc
    if times:
        scan.start_ns, scan.end_ns = min(times), max(times)
    return scan


def salvaged_messages(scan: SalvageScan, channel_ids: set[int],
                      start_ns: int | None = None) -> Iterator[tuple[int, int, bytes]]:
    """(channel id, log time, data) of the readable messages: file order, time order inside a chunk."""
    pending: list[tuple[int, int, bytes]] = []
    current = -1
    with scan.path.open('rb') as handle:
        try:
            for opcode, body, offset, chunk in _records(scan.path, handle):
                if chunk != current:
                    pending.sort(key=lambda item: item[1])
                    yield from pending
                    pending, current = [], chunk
                if opcode != _MESSAGE:
                    continue
                channel_id, log_time = _message_header(scan.path, body, offset)
                if channel_id in channel_ids and (start_ns is None or log_time >= start_ns):
                    message = (channel_id, log_time, body[_MESSAGE_HEADER.size:])
                    if chunk < 0:
                        yield message
                    else:
                        pending.append(message)
        except BagError:
            pass  # scan_mcap has recorded where the file is damaged; the readable part ends here
    pending.sort(key=lambda item: item[1])
    yield from pending
