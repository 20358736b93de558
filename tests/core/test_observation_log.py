"""Observations and their durable JSON-lines log: round trip, bad lines, power-loss cuts, resets, unwritable folders."""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

from jointdep_core import observation_log as log_module
from jointdep_core.observation_log import (
    ObservationLogError, append_observations, archive_name, check_writable, open_log, read_observation_log,
    read_resets, repair_log, reset_log, resets_path,
)
from jointdep_core.observations import Observation, ObservationError, format_identity, observation_identity

EXAMPLE = '{"step": 3, "joint": "drawer", "locked": true, "positions": {"key": 1.4, "drawer": 0.0}, "source": "sim"}'


def test_the_issue_example_line_parses() -> None:
    observation = Observation.from_json(EXAMPLE)
    assert observation == Observation(3, 'drawer', True, {'key': 1.4, 'drawer': 0.0}, 'sim')
    assert json.loads(observation.to_json()) == {**json.loads(EXAMPLE), 'index': 0}


def test_append_then_read_round_trips(tmp_path: Path) -> None:
    path = tmp_path / 'log.jsonl'
    first = [Observation(0, 'drawer', True, {'key': 0.0, 'drawer': 0.0}, 'failed_motion'),
             Observation(1, 'key', False, {'key': 0.5, 'drawer': 0.0}, 'sim')]
    append_observations(path, first[:1])
    append_observations(path, first[1:])
    log = read_observation_log(path)
    assert log.observations == tuple(first) and log.problems == ()
    assert path.read_text(encoding='utf-8').count('\n') == 2


def test_bad_lines_are_reported_with_their_number_and_good_lines_kept(tmp_path: Path) -> None:
    path = tmp_path / 'log.jsonl'
    good = Observation(0, 'drawer', True, {'key': 0.0, 'drawer': 0.0}, 'sim').to_json()
    lines = [good, '{"step": 1, "joint": "drawer"', '', good.replace('"step": 0', '"step": 2'),
             '{"step": 3, "joint": "key", "locked": "yes", "positions": {}}',
             '{"step": 4, "joint": "key", "locked": false, "positions": {"key": NaN}}',
             '{"step": 5, "locked": false, "positions": {}}', '[1, 2]',
             '{"step": -1, "joint": "key", "locked": false, "positions": {}}',
             '{"step": 6, "joint": "key", "locked": false, "positions": {}, "colour": 1}',
             '{"step": 7, "joint": "key", "locked": false, "positions": [1]}']
    path.write_text('\n'.join(lines) + '\n', encoding='utf-8')
    log = read_observation_log(path)
    assert [o.step for o in log.observations] == [0, 2]
    assert len(log.problems) == 8
    expected = [(2, 'not valid JSON'), (5, "locked: expected true or false, got 'yes'"),
                (6, 'positions.key: expected a finite number, got nan'), (7, "missing key 'joint'"),
                (8, 'expected a JSON object, got list'), (9, 'step: expected an integer >= 0, got -1'),
                (10, "unknown key 'colour'"), (11, 'positions: expected a mapping of joint name to position')]
    for problem, (line, text) in zip(log.problems, expected):
        assert problem.startswith(f'{path}:{line}: {text}')


def test_reading_a_missing_log_raises(tmp_path: Path) -> None:
    with pytest.raises(ObservationError, match=r'missing\.jsonl: cannot read'):
        read_observation_log(tmp_path / 'missing.jsonl')


def test_appending_to_an_unwritable_place_raises(tmp_path: Path) -> None:
    with pytest.raises(ObservationError, match='cannot append'):
        append_observations(tmp_path / 'no' / 'such' / 'dir.jsonl', [])


@pytest.mark.parametrize(('fields', 'message'), [
    ((1.5, 'drawer', True, {}, ''), r'step: expected an integer >= 0, got 1\.5'),
    ((0, '', True, {}, ''), "joint: expected a non-empty string, got ''"),
    ((0, 'drawer', 1, {}, ''), 'locked: expected true or false, got 1'),
    ((0, 'drawer', True, {'key': float('inf')}, ''), 'positions.key: expected a finite number, got inf'),
    ((0, 'drawer', True, {}, 3), 'source: expected a string, got 3'),
    ((0, 'drawer', True, {}, '', '', 0.0, -1), 'index: expected an integer >= 0, got -1'),
])
def test_malformed_observation_raises(fields: tuple[object, ...], message: str) -> None:
    with pytest.raises(ObservationError, match=message):
        Observation(*fields)  # type: ignore[arg-type]


OBSERVATIONS = [Observation(0, 'drawer', True, {'key': 0.0, 'drawer': 0.0}, 'failed_motion'),
                Observation(1, 'key', False, {'key': 0.5, 'drawer': 0.0}, 'sim', 'run1'),
                Observation(2, 'drawer', False, {'key': 1.45, 'drawer': 0.0}, 'human', 'run1', 0.05)]


def test_the_old_import_path_still_gives_the_log_functions() -> None:
    from jointdep_core import observations
    assert observations.read_observation_log is read_observation_log
    assert observations.append_observations is append_observations
    with pytest.raises(AttributeError, match='has no attribute'):
        observations.no_such_name  # noqa: B018


def _log_with_cut_last_line(path: Path, cut: int) -> bytes:
    """Two complete lines, then the first `cut` bytes of the third (what a power loss leaves)."""
    last = OBSERVATIONS[2].to_json().encode()
    data = b''.join(o.to_json().encode() + b'\n' for o in OBSERVATIONS[:2]) + last[:cut]
    path.write_bytes(data)
    return last


def test_a_power_loss_cut_at_every_byte_of_the_last_line_loses_only_that_line(tmp_path: Path) -> None:
    path = tmp_path / 'log.jsonl'
    length = len(OBSERVATIONS[2].to_json().encode())
    for cut in range(1, length):
        _log_with_cut_last_line(path, cut)
        read = read_observation_log(path)
        assert read.observations == tuple(OBSERVATIONS[:2]), cut
        assert read.problems == ()
        assert read.damage is not None and read.damage.line == 3 and read.damage.length == cut
        damage = repair_log(path)
        assert damage is not None and damage.line == 3 and damage.length == cut, cut
        assert str(damage).startswith(f'{path}:3: last line cut short after {cut} bytes')
        assert path.read_bytes() == b''.join(o.to_json().encode() + b'\n' for o in OBSERVATIONS[:2])
        # the log goes on as if the cut line had never been written
        append_observations(path, OBSERVATIONS[2:])
        assert read_observation_log(path).observations == tuple(OBSERVATIONS)
        assert repair_log(path) is None


def test_a_complete_last_line_that_only_lacks_its_newline_is_kept(tmp_path: Path) -> None:
    path = tmp_path / 'log.jsonl'
    _log_with_cut_last_line(path, len(OBSERVATIONS[2].to_json().encode()))
    read = read_observation_log(path)
    assert read.observations == tuple(OBSERVATIONS) and read.damage is None
    later = Observation(3, 'key', True, {'key': 0.0, 'drawer': 0.1}, 'sim', 'run1')
    append_observations(path, [later])                  # the newline is written before the new line
    assert read_observation_log(path).observations == (*OBSERVATIONS, later)
    assert path.read_text().count('\n') == 4
    _log_with_cut_last_line(path, len(OBSERVATIONS[2].to_json().encode()))
    assert repair_log(path) is None                       # repair keeps it too, and terminates it
    assert path.read_bytes().endswith(b'}\n') and read_observation_log(path).observations == tuple(OBSERVATIONS)


def test_a_tail_of_zero_bytes_left_by_a_crash_is_damage(tmp_path: Path) -> None:
    path = tmp_path / 'log.jsonl'
    path.write_bytes(OBSERVATIONS[0].to_json().encode() + b'\n' + b'\x00' * 512)
    damage = repair_log(path)
    assert damage is not None and damage.line == 2 and damage.length == 512
    assert read_observation_log(path).observations == tuple(OBSERVATIONS[:1]) == open_log(path).observations


def test_invalid_utf8_in_the_middle_is_a_problem_of_its_line(tmp_path: Path) -> None:
    path = tmp_path / 'log.jsonl'
    path.write_bytes(OBSERVATIONS[0].to_json().encode() + b'\n\xff\xfe\n' + OBSERVATIONS[1].to_json().encode() + b'\n')
    read = read_observation_log(path)
    assert read.observations == tuple(OBSERVATIONS[:2])
    assert len(read.problems) == 1 and read.problems[0].startswith(f'{path}:2: not valid UTF-8')


def test_repairing_a_missing_or_sound_log_changes_nothing(tmp_path: Path) -> None:
    assert repair_log(tmp_path / 'none.jsonl') is None
    path = tmp_path / 'log.jsonl'
    append_observations(path, OBSERVATIONS)
    before = path.read_bytes()
    assert repair_log(path) is None and path.read_bytes() == before


def test_appends_are_fsynced(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    synced: list[int] = []
    real = os.fsync
    monkeypatch.setattr(log_module.os, 'fsync', lambda fd: (synced.append(fd), real(fd))[1])
    append_observations(tmp_path / 'log.jsonl', OBSERVATIONS[:1])
    assert len(synced) == 1


# --- start-up checks ---------------------------------------------------------------------------

def test_check_writable_accepts_a_new_folder_and_leaves_no_probe(tmp_path: Path) -> None:
    path = tmp_path / 'deep' / 'er' / 'log.jsonl'
    check_writable(path)
    assert path.parent.is_dir() and list(path.parent.iterdir()) == []


def test_check_writable_refuses_a_folder_under_a_file(tmp_path: Path) -> None:
    (tmp_path / 'file').write_text('x')
    with pytest.raises(ObservationLogError, match=r'log\.jsonl: cannot create the folder .*file'):
        check_writable(tmp_path / 'file' / 'log.jsonl')


@contextlib.contextmanager
def _tmpfs(folder: Path, options: str) -> Iterator[Path]:
    """A tmpfs mounted on `folder` for the test's duration: a real read-only or full file system (needs root)."""
    if os.geteuid() != 0:
        pytest.fail(f'mounting a tmpfs ({options}) needs root, which this test requires')
    folder.mkdir()
    subprocess.run(['mount', '-t', 'tmpfs', '-o', options, 'tmpfs', str(folder)], check=True)
    try:
        yield folder
    finally:
        subprocess.run(['umount', str(folder)], check=True)


def test_check_writable_refuses_a_full_file_system(tmp_path: Path) -> None:
    with _tmpfs(tmp_path / 'full', 'size=64k') as folder:
        with pytest.raises(OSError, match='No space left'), (folder / 'filler').open('wb') as filler:
            while True:
                filler.write(b'x' * 4096)
                filler.flush()
        with pytest.raises(ObservationLogError, match=r'cannot be written \(read-only or full\?\): .*No space left'):
            check_writable(folder / 'log.jsonl')
        assert [entry.name for entry in folder.iterdir()] == ['filler']


def test_check_writable_refuses_a_read_only_file_system(tmp_path: Path) -> None:
    with _tmpfs(tmp_path / 'ro', 'ro,size=64k') as folder:
        with pytest.raises(ObservationLogError, match=r'cannot be written \(read-only or full\?\): .*Read-only'):
            check_writable(folder / 'log.jsonl')


def test_check_writable_refuses_a_folder_in_place_of_the_log(tmp_path: Path) -> None:
    (tmp_path / 'log.jsonl').mkdir()
    with pytest.raises(ObservationLogError, match='is a folder, not an observation log'):
        check_writable(tmp_path / 'log.jsonl')


def test_appending_to_a_full_device_raises() -> None:
    if not Path('/dev/full').exists():
        pytest.skip('no /dev/full')
    with pytest.raises(ObservationLogError, match=r'/dev/full: cannot append \(ENOSPC\): No space left on device'):
        append_observations('/dev/full', OBSERVATIONS[:1])


def test_open_log_creates_repairs_and_reads(tmp_path: Path) -> None:
    path = tmp_path / 'log.jsonl'
    opened = open_log(path)
    assert opened.created and opened.observations == () and opened.epoch == 0 and path.exists()
    _log_with_cut_last_line(path, 10)
    opened = open_log(path)
    assert not opened.created and opened.observations == tuple(OBSERVATIONS[:2])
    assert opened.damage is not None and opened.damage.line == 3


# --- resets ------------------------------------------------------------------------------------

def test_reset_archives_the_log_and_records_the_cleared_keys(tmp_path: Path) -> None:
    path = tmp_path / 'obs.jsonl'
    append_observations(path, OBSERVATIONS[:2])
    reset = reset_log(path)
    assert reset.epoch == 1 and reset.archive == tmp_path / 'obs.1.jsonl' and reset.cleared == 2
    assert path.read_text() == '' and read_observation_log(reset.archive).observations == tuple(OBSERVATIONS[:2])
    ledger = read_resets(path)
    assert ledger.epoch == 1 and ledger.cleared == {observation_identity(o) for o in OBSERVATIONS[:2]}
    assert json.loads(resets_path(path).read_text())['keys'] == ['/0/0', 'run1/1/0']
    append_observations(path, OBSERVATIONS[2:])
    second = reset_log(path)
    assert second.epoch == 2 and second.archive == tmp_path / 'obs.2.jsonl'
    assert read_resets(path).cleared == {observation_identity(o) for o in OBSERVATIONS}
    assert archive_name(path) == tmp_path / 'obs.3.jsonl'


def test_after_a_reset_a_restart_does_not_take_the_cleared_observations_again(tmp_path: Path) -> None:
    path = tmp_path / 'obs.jsonl'
    append_observations(path, OBSERVATIONS[:2])
    reset_log(path)
    # a publisher's history offers the old observations to the restarted node, which logs them (a bug
    # the ledger makes harmless) or checks them against `cleared` first (what belief_node does)
    opened = open_log(path)
    assert opened.epoch == 1 and opened.observations == ()
    assert all(observation_identity(o) in opened.cleared for o in OBSERVATIONS[:2])
    assert observation_identity(OBSERVATIONS[2]) not in opened.cleared
    append_observations(path, OBSERVATIONS)
    reopened = open_log(path)
    assert reopened.observations == (OBSERVATIONS[2],)
    assert reopened.problems == (f'{path}: 2 observations cleared by a reset were in the log; not used',)


def test_a_reset_interrupted_after_its_record_is_finished_at_start_up(tmp_path: Path) -> None:
    path = tmp_path / 'obs.jsonl'
    append_observations(path, OBSERVATIONS[:2])
    keys = [format_identity(o) for o in OBSERVATIONS[:2]]
    resets_path(path).write_text(json.dumps({'epoch': 1, 'archive': 'obs.1.jsonl', 'keys': keys}) + '\n')
    opened = open_log(path)                 # the crash came before the rename
    assert opened.finished_reset is not None and opened.finished_reset.epoch == 1
    assert opened.epoch == 1 and opened.observations == () and path.read_text() == ''
    assert read_observation_log(tmp_path / 'obs.1.jsonl').observations == tuple(OBSERVATIONS[:2])
    assert open_log(path).finished_reset is None


def test_an_interrupted_reset_never_moves_newer_evidence(tmp_path: Path) -> None:
    path = tmp_path / 'obs.jsonl'
    append_observations(path, OBSERVATIONS[:1])
    reset_log(path)
    (tmp_path / 'obs.1.jsonl').unlink()     # the archive deleted by hand
    append_observations(path, OBSERVATIONS[1:])
    opened = open_log(path)
    assert opened.finished_reset is None and opened.observations == tuple(OBSERVATIONS[1:])


def test_a_reset_record_cut_by_a_crash_is_a_reset_that_did_not_happen(tmp_path: Path) -> None:
    path = tmp_path / 'obs.jsonl'
    append_observations(path, OBSERVATIONS[:2])
    record = json.dumps({'epoch': 1, 'archive': 'obs.1.jsonl', 'keys': [format_identity(OBSERVATIONS[0])]})
    resets_path(path).write_text(record[:25])
    opened = open_log(path)
    assert opened.epoch == 0 and opened.observations == tuple(OBSERVATIONS[:2])
    reset = reset_log(path)                  # the next reset replaces the cut record
    assert reset.epoch == 1 and read_resets(path).epoch == 1
    assert resets_path(path).read_text().count('\n') == 1


def test_a_corrupt_reset_ledger_is_an_error_naming_its_line(tmp_path: Path) -> None:
    path = tmp_path / 'obs.jsonl'
    resets_path(path).write_text('{"epoch": 1, "archive": "obs.1.jsonl", "keys": []}\n{"epoch": 5}\n')
    with pytest.raises(ObservationLogError, match=r'obs\.jsonl\.resets:2: not a reset record'):
        read_resets(path)
    resets_path(path).write_text('{"epoch": 2, "archive": "obs.1.jsonl", "keys": []}\n')
    with pytest.raises(ObservationLogError, match=r'obs\.jsonl\.resets:1: expected reset 1'):
        read_resets(path)


def test_a_reset_of_a_missing_log_still_counts(tmp_path: Path) -> None:
    path = tmp_path / 'obs.jsonl'
    reset = reset_log(path)
    assert reset.epoch == 1 and reset.cleared == 0 and path.exists() and reset.archive.exists()


def test_a_copied_line_is_taken_once_and_the_first_of_an_identity_is_kept(tmp_path: Path) -> None:
    path = tmp_path / 'log.jsonl'
    first = Observation(1, 'drawer', True, {'key': 0.0, 'drawer': 0.0}, 'sim', 'run-a')
    other = Observation(2, 'key', False, {'key': 0.5, 'drawer': 0.0}, 'sim', 'run-a')
    flipped = Observation(1, 'drawer', False, {'key': 0.1, 'drawer': 0.0}, 'sim', 'run-a')
    of_another_run = Observation(1, 'drawer', True, {'key': 0.0, 'drawer': 0.0}, 'sim', 'run-b')
    append_observations(path, [first, other, first, flipped, of_another_run])
    log = read_observation_log(path)
    assert log.observations == (first, other, of_another_run)
    assert len(log.problems) == 2
    assert all(f'{path}:{line}: observation run-a/1/0 (drawer, sim) is already on line 1' in problem
               for line, problem in zip((3, 4), log.problems))
    assert open_log(path).observations == (first, other, of_another_run)


def test_an_exact_copy_of_a_line_is_counted_once(tmp_path: Path) -> None:
    path = tmp_path / 'log.jsonl'
    line = Observation(4, 'key', False, {'key': 0.5, 'drawer': 0.0}, 'sim', 'run-a', index=1).to_json()
    path.write_text(f'{line}\n{line}\n', encoding='utf-8')
    log = read_observation_log(path)
    assert [observation_identity(o) for o in log.observations] == [('run-a', 4, 1)]
    assert log.problems == (f'{path}:2: observation run-a/4/1 (key, sim) is already on line 1: the copy is skipped',)


def test_two_observations_of_one_step_joint_and_source_are_two_by_their_index(tmp_path: Path) -> None:
    path = tmp_path / 'log.jsonl'
    twice = [Observation(3, 'drawer', True, {'key': 0.0, 'drawer': 0.0}, 'sim', 'run-a', index=index)
             for index in (0, 1)]
    append_observations(path, twice)
    log = read_observation_log(path)
    assert log.observations == tuple(twice) and log.problems == ()


def test_a_log_written_without_indexes_loads_every_observation_numbered_within_its_step(tmp_path: Path) -> None:
    path = tmp_path / 'log.jsonl'
    old = [{'step': 0, 'joint': 'drawer', 'locked': True, 'positions': {'key': 0.0, 'drawer': 0.0}, 'source': 'sweep'},
           {'step': 0, 'joint': 'key', 'locked': False, 'positions': {'key': 0.0, 'drawer': 0.0}, 'source': 'sweep'},
           {'step': 1, 'joint': 'drawer', 'locked': True, 'positions': {'key': 0.0, 'drawer': 0.0},
            'source': 'failed_motion', 'exploration': 'x1'},
           {'step': 1, 'joint': 'drawer', 'locked': True, 'positions': {'key': 0.0, 'drawer': 0.0}, 'source': 'sim',
            'exploration': 'x1'},
           {'step': 1, 'joint': 'key', 'locked': False, 'positions': {'key': 0.2, 'drawer': 0.0}, 'source': 'sim',
            'exploration': 'x2'}]
    lines = [json.dumps(record) for record in old]
    path.write_text('\n'.join([*lines, lines[3]]) + '\n', encoding='utf-8')      # the last line: a copy
    log = read_observation_log(path)
    assert [observation_identity(o) for o in log.observations] == [('', 0, 0), ('', 0, 1), ('x1', 1, 0),
                                                                   ('x1', 1, 1), ('x2', 1, 0)]
    assert [o.source for o in log.observations] == [record['source'] for record in old]
    assert len(log.problems) == 1 and log.problems[0].startswith(f'{path}:6: observation x1/1/1 (drawer, sim)')
    opened = open_log(path)
    assert len(opened.observations) == 5
    append_observations(path, [Observation(2, 'key', True, {'key': 0.3, 'drawer': 0.0}, 'sim', 'x1')])
    assert len(read_observation_log(path).observations) == 6      # a new line after the old ones


def test_a_ledger_of_json_line_keys_clears_the_identities_the_log_had(tmp_path: Path) -> None:
    path = tmp_path / 'obs.jsonl'
    step = [{'step': 1, 'joint': joint, 'locked': True, 'positions': {'key': 0.0, 'drawer': 0.0}, 'source': source,
             'exploration': 'x1'} for joint, source in (('drawer', 'failed_motion'), ('key', 'sim'))]
    keys = sorted(json.dumps(record) for record in step)
    resets_path(path).write_text(json.dumps({'epoch': 1, 'archive': 'obs.1.jsonl', 'keys': keys}) + '\n')
    (tmp_path / 'obs.1.jsonl').write_text(''.join(json.dumps(record) + '\n' for record in step))
    assert read_resets(path).cleared == {('x1', 1, 0), ('x1', 1, 1)}
    assert open_log(path).cleared == {observation_identity(o)
                                      for o in read_observation_log(tmp_path / 'obs.1.jsonl').observations}
    resets_path(path).write_text(json.dumps({'epoch': 1, 'archive': 'obs.1.jsonl', 'keys': ['nonsense']}) + '\n')
    with pytest.raises(ObservationLogError, match=r"resets:1: key 'nonsense' is neither exploration/step/index"):
        read_resets(path)
