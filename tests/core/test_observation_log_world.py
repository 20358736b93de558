"""The world an observation log was written for, and which log a run writes (a new one unless it resumes)."""

from __future__ import annotations

import dataclasses
from datetime import datetime
from pathlib import Path

import pytest

from jointdep_core.observation_log import (LogWorld, LogWorldError, ObservationLogError, append_observations,
                                           check_log_world, open_log, read_log_world, read_observation_log,
                                           reset_log, world_path)
from jointdep_core.observations import Observation
from jointdep_core.run_logs import choose_log, fresh_log, newest_log
from jointdep_core.world import load_world, resolve_world, world_to_yaml

CABINET = resolve_world('pr2_cabinet')
OBSERVATIONS = [Observation(0, 'drawer', True, {'drawer': 0.0, 'key': 0.0}, 'sweep'),
                Observation(1, 'key', False, {'drawer': 0.0, 'key': 1.4}, 'sim')]


def test_a_new_log_records_its_world_and_a_reset_keeps_it(tmp_path: Path) -> None:
    log = tmp_path / 'obs.jsonl'
    open_log(log, LogWorld.of(CABINET))
    assert read_log_world(log) == LogWorld.of(CABINET)
    assert read_log_world(log).joints == ('drawer', 'key') and read_log_world(log).digest.startswith('sha256:')
    append_observations(log, OBSERVATIONS)
    reset_log(log)
    assert open_log(log, LogWorld.of(CABINET)).epoch == 1
    assert read_observation_log(log).observations == ()      # the log itself stays one observation per line


def test_the_digest_is_the_same_for_a_world_loaded_from_its_name_or_from_its_yaml(tmp_path: Path) -> None:
    file = tmp_path / 'world.yaml'
    file.write_text(world_to_yaml(CABINET), encoding='utf-8')
    assert LogWorld.of(load_world(str(file))) == LogWorld.of(CABINET)


def test_a_log_of_another_world_is_refused_naming_both(tmp_path: Path) -> None:
    log = tmp_path / 'obs.jsonl'
    open_log(log, LogWorld.of(CABINET))
    append_observations(log, OBSERVATIONS)
    other = LogWorld.of(resolve_world('cupboard_with_lock'))
    with pytest.raises(LogWorldError, match=r"obs\.jsonl holds an exploration of world 'pr2_cabinet' .*, not of "
                                            r"world 'cupboard_with_lock'"):
        open_log(log, other)
    assert read_log_world(log) == LogWorld.of(CABINET)        # the refused open changed nothing


def test_a_log_of_another_version_of_the_same_world_is_refused(tmp_path: Path) -> None:
    log = tmp_path / 'obs.jsonl'
    open_log(log, LogWorld.of(CABINET))
    drawer = dataclasses.replace(CABINET.joint('drawer'), upper=0.30)
    changed = dataclasses.replace(CABINET, joints=(drawer, CABINET.joint('key')))
    assert changed.names == CABINET.names and changed.name == CABINET.name
    with pytest.raises(LogWorldError, match="another version of world 'pr2_cabinet'"):
        check_log_world(log, LogWorld.of(changed))


def test_an_old_log_without_a_world_record_is_read_checked_by_its_joint_names_and_adopted(tmp_path: Path) -> None:
    log = tmp_path / 'old.jsonl'
    append_observations(log, OBSERVATIONS)
    assert not world_path(log).exists()
    with pytest.raises(LogWorldError, match=r"step 0 names drawer, key; the world has door, key"):
        open_log(log, LogWorld.of(resolve_world('cupboard_with_lock')))
    assert not world_path(log).exists()
    opened = open_log(log, LogWorld.of(CABINET))
    assert opened.observations == tuple(OBSERVATIONS)
    assert read_log_world(log) == LogWorld.of(CABINET)


def test_a_damaged_world_record_is_an_error_naming_it(tmp_path: Path) -> None:
    log = tmp_path / 'obs.jsonl'
    world_path(log).write_text('{"world": 3}', encoding='utf-8')
    with pytest.raises(ObservationLogError, match=r'obs\.jsonl\.world: not a world record'):
        read_log_world(log)


def test_fresh_logs_are_named_by_time_and_never_taken_twice(tmp_path: Path) -> None:
    now = datetime(2026, 1, 2, 3, 4, 5)
    first = fresh_log(tmp_path, now)
    assert first.name == 'observations-20260102-030405.jsonl'
    first.touch()
    second = fresh_log(tmp_path, now)
    assert second.name == 'observations-20260102-030405-2.jsonl'
    second.touch()
    later = fresh_log(tmp_path, datetime(2026, 1, 2, 3, 4, 6))
    assert newest_log(tmp_path) == second
    later.touch()
    (tmp_path / 'observations-20270101-000000.motions.jsonl').touch()      # not a log of its own
    assert newest_log(tmp_path) == later


def test_choose_log_makes_a_new_one_and_refuses_to_mix_explorations(tmp_path: Path) -> None:
    new = choose_log(None, resume=False, folder=tmp_path)
    assert new.parent == tmp_path and new.name.startswith('observations-') and not new.exists()
    assert choose_log(tmp_path / 'mine.jsonl', resume=False, folder=tmp_path) == tmp_path / 'mine.jsonl'
    append_observations(new, OBSERVATIONS)
    with pytest.raises(ObservationLogError, match=r'already holds an exploration: --resume continues it; for a new '
                                                  r'exploration give another --log'):
        choose_log(new, resume=False, folder=tmp_path)
    assert choose_log(None, resume=True, folder=tmp_path) == new
    assert choose_log(new, resume=True, folder=tmp_path) == new


def test_resuming_needs_a_log_that_holds_observations(tmp_path: Path) -> None:
    with pytest.raises(ObservationLogError, match=r'resume:=true: no observation log in .* name the log with log:='):
        choose_log(None, resume=True, folder=tmp_path, log_option='log:=', resume_option='resume:=true')
    with pytest.raises(ObservationLogError, match=r'--resume: .*missing\.jsonl holds no observations to continue'):
        choose_log(tmp_path / 'missing.jsonl', resume=True, folder=tmp_path)
