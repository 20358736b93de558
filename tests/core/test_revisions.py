"""Revisions of a state: increasing within a run and across restarts, reserved a block per durable write of a record
(or, without one, from the wall clock)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from jointdep_core.observation_log import ObservationLogError
from jointdep_core.revisions import REVISION_BLOCK, Revisions, revision_path


def test_revisions_count_from_one_and_reserve_a_block_per_write(tmp_path: Path) -> None:
    log = tmp_path / 'obs.jsonl'
    revisions = Revisions(log)
    assert revisions.last == 0
    assert [revisions.next() for _ in range(3)] == [1, 2, 3]
    assert json.loads(revision_path(log).read_text(encoding='utf-8')) == {'reserved': REVISION_BLOCK}
    for _ in range(REVISION_BLOCK - 3):
        revisions.next()
    assert revisions.next() == REVISION_BLOCK + 1
    assert json.loads(revision_path(log).read_text(encoding='utf-8')) == {'reserved': 2 * REVISION_BLOCK}


def test_a_restart_starts_above_every_revision_handed_out_for_the_log(tmp_path: Path) -> None:
    log = tmp_path / 'obs.jsonl'
    first = Revisions(log)
    handed_out = [first.next() for _ in range(5)]
    second = Revisions(log)                       # a restart, the first one never closed (a crash)
    restarted = second.next()
    assert restarted > max(handed_out)
    third = Revisions(log)
    assert third.next() > restarted
    assert Revisions(tmp_path / 'other.jsonl').next() == 1     # another log counts on its own


@pytest.mark.parametrize('content', ['not json', '{"reserved": -1}', '{"reserved": "7"}', '{}'])
def test_a_bad_revision_record_names_the_file(tmp_path: Path, content: str) -> None:
    log = tmp_path / 'obs.jsonl'
    revision_path(log).write_text(content, encoding='utf-8')
    with pytest.raises(ObservationLogError, match=r'obs\.jsonl\.revision'):
        Revisions(log)


def test_without_a_file_revisions_follow_the_wall_clock_above_an_earlier_run(tmp_path: Path) -> None:
    earlier = Revisions(None)
    handed_out = [earlier.next() for _ in range(3)]
    assert handed_out == sorted(set(handed_out)) and handed_out[0] > 1
    assert Revisions(None).next() > handed_out[-1]          # a restart, in memory only
    assert list(tmp_path.iterdir()) == []
