"""The motion journal: every entry kind survives a round trip, a torn last line is cut, a bad line is named."""

from __future__ import annotations

from pathlib import Path

import pytest

from jointdep_core.changepoint.errors import ChangePointError
from jointdep_core.changepoint.journal import EntryKind, JournalEntry, MotionJournal, read_journal
from jointdep_core.changepoint.stream import TrackedMotion


def _entries() -> list[JournalEntry]:
    motion = TrackedMotion('key', [0.0, 0.01], [0.5, 0.51], [1.0, 1.0], [0.05, float('nan')])
    return [JournalEntry(EntryKind.HEARD, '', positions={'drawer': 0.0, 'key': 0.5}),
            JournalEntry(EntryKind.STARTED, 'key'),
            JournalEntry(EntryKind.MOTION, 'key', motion),
            JournalEntry(EntryKind.LOST, 'drawer')]


def test_every_entry_kind_round_trips(tmp_path: Path) -> None:
    journal = MotionJournal(tmp_path / 'j.jsonl')
    for entry in _entries():
        journal.append(entry)
    read = read_journal(journal.path)
    assert [(e.kind, e.joint, e.positions) for e in read] == [(e.kind, e.joint, e.positions) for e in _entries()]
    assert {e.kind for e in read} == set(EntryKind)
    motion = read[2].motion
    assert motion is not None and motion.position == [0.5, 0.51] and motion.force[0] == 0.05


def test_a_torn_last_line_is_left_out_and_cut_when_reopened(tmp_path: Path) -> None:
    path = tmp_path / 'j.jsonl'
    journal = MotionJournal(path)
    journal.append(_entries()[0])
    with open(path, 'a', encoding='utf-8') as stream:
        stream.write('{"kind": "started", "jo')
    assert [e.kind for e in read_journal(path)] == [EntryKind.HEARD]
    MotionJournal(path)
    assert path.read_text(encoding='utf-8').endswith('\n')


def test_a_line_that_is_no_entry_is_named(tmp_path: Path) -> None:
    path = tmp_path / 'j.jsonl'
    path.write_text('{"kind": "heard", "joint": "", "positions": [1, 2]}\n', encoding='utf-8')
    with pytest.raises(ChangePointError, match='line 1 is not a journal entry'):
        read_journal(path)
