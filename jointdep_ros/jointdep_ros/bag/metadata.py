"""A bag directory's metadata.yaml (rosbag2 versions 1-9) read into plain values, with errors naming the key.

The metadata is what the recorder believed when it closed the bag; the storage files are what it
wrote. The reader compares the two (`compare.py`) and trusts the storage files.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Any

import yaml
from rosbags.interfaces import Qos

from .errors import BagError
from .qos import parse_offered_qos

__all__ = ['MAX_VERSION', 'BagMetadata', 'Compression', 'MetadataFile', 'MetadataTopic', 'read_metadata']

MAX_VERSION = 9  # the newest rosbag2 metadata version this reader knows (Jazzy writes 9)


class Compression(Enum):
    """How rosbag2 compressed a bag besides the storage's own chunk compression (metadata compression_mode)."""

    NONE = 'none'
    FILE = 'file'
    MESSAGE = 'message'


@dataclass(frozen=True)
class MetadataTopic:
    """A topic as metadata.yaml lists it; `qos_problem` says why its offered QoS text could not be read."""

    name: str
    msgtype: str
    serialization_format: str
    count: int
    offered_qos: tuple[Qos, ...]
    qos_problem: str | None


@dataclass(frozen=True)
class MetadataFile:
    """A storage file's entry in the per-file list of metadata version 5 and later."""

    name: str
    start_ns: int
    duration_ns: int
    count: int


@dataclass(frozen=True)
class BagMetadata:
    """What metadata.yaml says about the bag: storage, files, time range, counts, topics, custom data."""

    path: Path
    version: int
    storage: str
    files: tuple[Path, ...]
    compression: Compression
    start_ns: int
    duration_ns: int
    count: int
    topics: tuple[MetadataTopic, ...]
    file_info: tuple[MetadataFile, ...]
    custom_data: dict[str, str]
    ros_distro: str | None

    @property
    def end_ns(self) -> int:
        """The stamp of the last message according to the metadata (start + duration)."""
        return self.start_ns + self.duration_ns


class _Fields:
    """Typed look-ups in one mapping of the metadata, each error naming the file and the key path."""

    def __init__(self, source: Path, data: object, where: str) -> None:
        if not isinstance(data, dict):
            raise BagError(f'{source}: {where or "rosbag2_bagfile_information"}: expected a mapping, got {data!r}')
        self.source, self.data, self.where = source, data, where

    def _key(self, key: str) -> str:
        return f'{self.where}.{key}' if self.where else key

    def get(self, key: str, default: object = ...) -> object:
        if key in self.data:
            return self.data[key]
        if default is ...:
            raise BagError(f'{self.source}: key {self._key(key)} is missing')
        return default

    def count(self, key: str) -> int:
        value = self.get(key)
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise BagError(f'{self.source}: {self._key(key)}: expected a count, got {value!r}')
        return value

    def text(self, key: str, default: object = ...) -> str:
        value = self.get(key, default)
        if not isinstance(value, str):
            raise BagError(f'{self.source}: {self._key(key)}: expected text, got {value!r}')
        return value

    def nested(self, key: str, inner: str) -> int:
        return _Fields(self.source, self.get(key), self._key(key)).count(inner)

    def items(self, key: str) -> list[Any]:
        value = self.get(key, [])
        if value is None:
            return []
        if not isinstance(value, list):
            raise BagError(f'{self.source}: {self._key(key)}: expected a list, got {value!r}')
        return value


def _topic(source: Path, item: object, index: int) -> MetadataTopic:
    entry = _Fields(source, item, f'topics_with_message_count[{index}]')
    meta = _Fields(source, entry.get('topic_metadata'), f'{entry.where}.topic_metadata')
    raw_qos = meta.get('offered_qos_profiles', '')
    offered: list[Qos] = []
    problem = None
    try:
        offered = parse_offered_qos(raw_qos if isinstance(raw_qos, list | str) else str(raw_qos))
    except BagError as exc:
        problem = str(exc)
    return MetadataTopic(meta.text('name'), meta.text('type'), meta.text('serialization_format', 'cdr'),
                         entry.count('message_count'), tuple(offered), problem)


def _file(source: Path, item: object, index: int) -> MetadataFile:
    entry = _Fields(source, item, f'files[{index}]')
    return MetadataFile(Path(entry.text('path')).name, entry.nested('starting_time', 'nanoseconds_since_epoch'),
                        entry.nested('duration', 'nanoseconds'), entry.count('message_count'))


def _compression(info: _Fields) -> Compression:
    mode = info.text('compression_mode', '').strip().lower()
    try:
        compression = Compression(mode or 'none')
    except ValueError:
        raise BagError(f'{info.source}: compression_mode: unknown mode {mode!r} (expected file or message)') from None
    fmt = info.text('compression_format', '')
    if compression is not Compression.NONE and fmt != 'zstd':
        raise BagError(f'{info.source}: compression_format {fmt!r} is not supported (only zstd)')
    return compression


def read_metadata(directory: Path) -> BagMetadata:
    """The metadata of the bag directory `directory`; BagError naming the file and the key when it is unusable."""
    source = directory / 'metadata.yaml'
    if not source.is_file():
        storage = sorted(p.name for p in directory.iterdir() if p.suffix in ('.mcap', '.db3'))
        hint = f'; to read a storage file alone, pass it: {directory / storage[0]}' if storage else ''
        raise BagError(f'{source}: metadata.yaml is missing, {directory} is not a rosbag2 bag{hint}')
    try:
        document = yaml.safe_load(source.read_text(encoding='utf-8'))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise BagError(f'{source}: not rosbag2 metadata ({exc})') from exc
    if not isinstance(document, dict) or 'rosbag2_bagfile_information' not in document:
        raise BagError(f'{source}: not rosbag2 metadata (no rosbag2_bagfile_information)')
    info = _Fields(source, document['rosbag2_bagfile_information'], '')
    version = info.count('version')
    if version > MAX_VERSION:
        raise BagError(f'{source}: metadata version {version} is newer than this reader knows (1-{MAX_VERSION})')
    names = [Path(str(name)).name for name in info.items('relative_file_paths')]
    custom = info.get('custom_data', None)
    distro = info.get('ros_distro', None)
    return BagMetadata(
        source, version, info.text('storage_identifier'), tuple(directory / name for name in names),
        _compression(info), info.nested('starting_time', 'nanoseconds_since_epoch'),
        info.nested('duration', 'nanoseconds'), info.count('message_count'),
        tuple(_topic(source, item, i) for i, item in enumerate(info.items('topics_with_message_count'))),
        tuple(_file(source, item, i) for i, item in enumerate(info.items('files'))),
        {str(k): str(v) for k, v in custom.items()} if isinstance(custom, dict) else {},
        str(distro) if distro is not None else None)
