"""`jointdep bag info --verify`: read every message of every storage file and say whether the bag is complete.

A bag is complete when every storage file reads to its end without damage, agrees with its own
index, and holds at least the messages metadata.yaml counts, per topic and in total. MCAP files
are also walked record by record with the salvage scan (which checks every chunk), sqlite3
files get sqlite's quick_check. Where metadata and data disagree, the values read are compared.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import apsw

from .compare import Disagreement, StoredFacts, compare
from .errors import BagError
from .reader import BagReader
from .salvage import scan_mcap
from .storage import StorageFile, StorageKind

__all__ = ['FileCheck', 'Verification', 'format_verification', 'verify']


@dataclass(frozen=True)
class FileCheck:
    """One storage file: messages its index counts, messages read, first/last stamp read, damage found."""

    path: Path
    indexed: int
    read: int
    first_ns: int
    last_ns: int
    problem: str | None


@dataclass(frozen=True)
class Verification:
    """The result of reading a whole bag: per file, per topic, against the metadata."""

    path: Path
    files: tuple[FileCheck, ...]
    topics: dict[str, int]
    listed: dict[str, int] | None
    listed_total: int | None
    disagreements: tuple[Disagreement, ...]

    @property
    def read(self) -> int:
        """Messages read from all files."""
        return sum(f.read for f in self.files)

    @property
    def reasons(self) -> list[str]:
        """Why the bag is not complete (empty when it is): damage, then messages metadata.yaml counts but lacks."""
        found = [f'{f.path}: {f.problem}' if not f.problem.startswith(str(f.path)) else f.problem
                 for f in self.files if f.problem is not None]
        for name, count in (self.listed or {}).items():
            if self.topics.get(name, 0) < count:
                found.append(f'topic {name}: {count} messages in metadata.yaml, {self.topics.get(name, 0)} stored '
                             f'({count - self.topics.get(name, 0)} missing)')
        if self.listed_total is not None and self.read < self.listed_total:
            found.append(f'{self.listed_total} messages in metadata.yaml, {self.read} stored '
                         f'({self.listed_total - self.read} missing)')
        return found

    @property
    def complete(self) -> bool:
        """True when nothing is damaged or missing (the metadata may still disagree on other values)."""
        return not self.reasons


def _integrity(file: StorageFile) -> str | None:
    """The damage a full check of the file finds beyond reading its messages: record scan or quick_check."""
    if file.kind is StorageKind.MCAP:
        if file.salvaged:
            return None  # the scan ran when the file was opened; its damage is file.problem
        scan = scan_mcap(file.readable_path)
        return str(scan.problem) if scan.problem is not None else None
    try:
        connection = apsw.Connection(f'file:{file.readable_path}?immutable=1',
                                     flags=apsw.SQLITE_OPEN_READONLY | apsw.SQLITE_OPEN_URI)
        try:
            rows = [str(row[0]) for row in connection.execute('PRAGMA quick_check')]
        finally:
            connection.close()
    except apsw.Error as exc:
        return f'sqlite quick_check failed: {exc}'
    return None if rows == ['ok'] else f'sqlite quick_check: {"; ".join(rows)}'


def _check(file: StorageFile, topics: dict[str, int]) -> FileCheck:
    """Read every message of one file, counting per topic into `topics`."""
    read, first, last = 0, 0, 0
    problem: str | None = None
    try:
        for channel_id, timestamp, _ in file.messages(list(file.channels)):
            name = file.channels[channel_id].topic
            topics[name] = topics.get(name, 0) + 1
            first = timestamp if not read else min(first, timestamp)
            last = max(last, timestamp)
            read += 1
    except BagError as exc:
        problem = str(exc)
    if problem is None:
        problem = _integrity(file)
    if problem is None and read != file.count:
        problem = f'its index counts {file.count} messages, {read} were read'
    return FileCheck(file.path, file.count, read, first, last, problem)


def verify(path: Path | str) -> Verification:
    """Read every message of the bag at `path`; damage and missing messages are reported, not raised."""
    with BagReader(path) as bag:
        topics: dict[str, int] = {}
        checks = tuple(_check(file, topics) for file in bag.storage_files)
        disagreements: tuple[Disagreement, ...] = ()
        listed = listed_total = None
        if bag.metadata is not None:
            index = bag.stored_facts()
            stamps = [(c.first_ns, c.last_ns) for c in checks if c.read]
            facts = StoredFacts(
                sum(c.read for c in checks), min((s[0] for s in stamps), default=0),
                max((s[1] for s in stamps), default=0),
                tuple(dataclasses.replace(t, count=topics.get(t.name, 0)) for t in index.topics),
                {c.path.name: (c.read, c.first_ns) for c in checks})
            disagreements = tuple(compare(bag.metadata, facts))
            listed = {t.name: t.count for t in bag.metadata.topics}
            listed_total = bag.metadata.count
        return Verification(bag.path, checks, topics, listed, listed_total, disagreements)


def format_verification(result: Verification) -> str:
    """The verification as aligned lines, continuing the layout of `format_summary`."""
    lines = [f'Verified:          read every message of {len(result.files)} storage file(s): {result.read} messages']
    for check in result.files:
        state = 'ok' if check.problem is None else 'DAMAGED'
        lines.append(f'                   {check.path.name}: {check.read} read, {check.indexed} in its index, {state}')
    reasons = result.reasons
    lines.append('Complete:          ' + ('yes' if not reasons else 'no'))
    lines += [f'                   {reason}' for reason in reasons]
    for index, disagreement in enumerate(result.disagreements):
        lines.append(f'{"Metadata differs:  " if index == 0 else " " * 19}{disagreement}')
    if result.listed is not None and not result.disagreements:
        lines.append('Metadata differs:  nothing (metadata.yaml agrees with the messages read)')
    return '\n'.join(lines)
