"""The motion journal of a border learner: finished motions as JSON lines, so a restarted learner relearns them.

cpd_node writes a `started` line when a joint starts to move and, once the motion is finished, a
`motion` line with all its samples before it learns from it (flushed and fsynced, as the
observation log is). Replaying the journal through the same BorderLearning rebuilds every profile
and motion count exactly. A `started` line with no motion after it is a motion the learner died
in: replay counts it as `lost` (and the learner appends a `lost` line), so a planner waiting for
that motion's count is not left waiting. A `heard` line holds the configuration when the learner first
heard the robot, so that a restarted learner can tell which joints moved while it was down.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Any

from jointdep_core.changepoint.errors import ChangePointError
from jointdep_core.changepoint.stream import TrackedMotion

__all__ = ['EntryKind', 'JournalEntry', 'MotionJournal', 'read_journal']


class EntryKind(Enum):
    """What a journal line records."""

    STARTED = 'started'    # a joint started to move
    MOTION = 'motion'      # a finished motion with its samples
    LOST = 'lost'          # a motion in progress when the learner stopped: counted, not learned from
    HEARD = 'heard'        # the first joint state the learner heard: the configuration then


@dataclass(frozen=True)
class JournalEntry:
    """One line: its kind, the joint ('' for HEARD), for MOTION the samples, for HEARD the positions."""

    kind: EntryKind
    joint: str
    motion: TrackedMotion | None = None
    positions: dict[str, float] | None = None


def _line(entry: JournalEntry) -> str:
    record: dict[str, Any] = {'kind': entry.kind.value, 'joint': entry.joint}
    if entry.motion is not None:
        m = entry.motion
        record.update(t=m.t, position=m.position, velocity=m.velocity, force=m.force)
    if entry.positions is not None:
        record['positions'] = entry.positions
    return json.dumps(record, allow_nan=True, separators=(',', ':')) + '\n'


def _entry(text: str, number: int, path: Path) -> JournalEntry:
    try:
        record = json.loads(text)
        kind = EntryKind(record['kind'])
        joint = str(record['joint'])
        motion = None
        positions = ({str(name): float(q) for name, q in record['positions'].items()}
                     if kind is EntryKind.HEARD else None)
        if kind is EntryKind.MOTION:
            motion = TrackedMotion(joint, [float(v) for v in record['t']], [float(v) for v in record['position']],
                                   [float(v) for v in record['velocity']], [float(v) for v in record['force']])
    except (ValueError, KeyError, TypeError, AttributeError) as exc:
        raise ChangePointError(f'{path}: line {number} is not a journal entry: {exc}') from exc
    return JournalEntry(kind, joint, motion, positions)


def read_journal(path: str | Path) -> list[JournalEntry]:
    """The entries of a journal (none if it does not exist); a partly written last line is left out."""
    journal = Path(path)
    if not journal.exists():
        return []
    try:
        text = journal.read_text(encoding='utf-8')
    except OSError as exc:
        raise ChangePointError(f'{journal}: cannot read the motion journal: {exc}') from exc
    lines = text.split('\n')
    complete = lines[:-1]            # the text after the last newline is an unfinished line (or empty)
    return [_entry(line, number, journal) for number, line in enumerate(complete, start=1) if line.strip()]


class MotionJournal:
    """Appends entries to one journal file (flushed and fsynced); cuts a partly written last line when opened."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        try:
            if self.path.exists():
                data = self.path.read_bytes()
                end = data.rfind(b'\n') + 1
                if end != len(data):
                    with open(self.path, 'r+b') as stream:
                        stream.truncate(end)
            else:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self.path.touch()
        except OSError as exc:
            raise ChangePointError(f'{self.path}: cannot open the motion journal: {exc}') from exc

    def append(self, entry: JournalEntry) -> None:
        """Write one entry durably; ChangePointError if the file cannot be written."""
        try:
            with open(self.path, 'ab') as stream:
                stream.write(_line(entry).encode('utf-8'))
                stream.flush()
                os.fsync(stream.fileno())
        except OSError as exc:
            raise ChangePointError(f'{self.path}: cannot append to the motion journal: {exc}') from exc
