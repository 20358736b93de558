"""Observations and their JSON-lines log: round trip, bad lines reported by number, good lines kept."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from jointdep_core.observations import (
    Observation, ObservationError, append_observations, read_observation_log,
)

EXAMPLE = '{"step": 3, "joint": "drawer", "locked": true, "positions": {"key": 1.4, "drawer": 0.0}, "source": "sim"}'


def test_the_issue_example_line_parses() -> None:
    observation = Observation.from_json(EXAMPLE)
    assert observation == Observation(3, 'drawer', True, {'key': 1.4, 'drawer': 0.0}, 'sim')
    assert json.loads(observation.to_json()) == json.loads(EXAMPLE)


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
])
def test_malformed_observation_raises(fields: tuple[object, ...], message: str) -> None:
    with pytest.raises(ObservationError, match=message):
        Observation(*fields)  # type: ignore[arg-type]
