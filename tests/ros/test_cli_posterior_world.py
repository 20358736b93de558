"""`jointdep posterior` and `jointdep world`: the verbs print what the core computes."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from jointdep_core.belief import Belief
from jointdep_core.observations import Observation, append_observations
from jointdep_core.segments import Segmentation, SegmentationError
from jointdep_core.segments_file import read_segmentations, write_segmentations
from jointdep_core.world import load_world, random_environment
from jointdep_ros.cli.main import main

OBSERVATIONS = [Observation(0, 'drawer', True, {'key': 0.2, 'drawer': 0.0}, 'sim'),
                Observation(1, 'drawer', False, {'key': 1.4, 'drawer': 0.0}, 'sim')]


def key_segmentation() -> Segmentation:
    border = np.full(Segmentation.constant('key', 0.0, 3.1416, math.radians(1.0), 0.0).bins, 1e-3)
    border[[72, 92]] = 0.9
    return Segmentation('key', 0.0, 3.1416, math.radians(1.0), border)


def test_posterior_json_matches_the_core(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log, seg = tmp_path / 'log.jsonl', tmp_path / 'SEG.json'
    append_observations(log, OBSERVATIONS)
    write_segmentations(seg, {'key': key_segmentation()})
    assert main(['posterior', '--world', 'pr2_cabinet', '--observations', str(log), '--segments', str(seg),
                 '--json']) == 0
    printed = json.loads(capsys.readouterr().out)
    belief = Belief(load_world('pr2_cabinet'), segmentations={'key': key_segmentation()})
    belief.extend(OBSERVATIONS)
    assert printed == {'joints': belief.posteriors(), 'entropy_sum': belief.entropy_sum()}


def test_posterior_without_cpd_uses_the_baseline_and_reports_bad_lines(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log, seg = tmp_path / 'log.jsonl', tmp_path / 'SEG.json'
    append_observations(log, OBSERVATIONS)
    with open(log, 'a', encoding='utf-8') as stream:
        stream.write('{"step": 2\n')
        stream.write(Observation(3, 'door', True, {'key': 0.0, 'drawer': 0.0}).to_json() + '\n')
    write_segmentations(seg, {'key': key_segmentation()})
    assert main(['posterior', '--world', 'pr2_cabinet', '--observations', str(log), '--segments', str(seg),
                 '--no-cpd']) == 0
    out, err = capsys.readouterr()
    belief = Belief(load_world('pr2_cabinet'), use_changepoints=False)
    belief.extend(OBSERVATIONS)
    assert f'drawer: key {belief.posterior("drawer")["key"]:.3f}' in out
    assert '2 observations, constant borders' in out
    assert f'{log}:3: not valid JSON' in err
    assert "skipped step 3: unknown joint 'door'" in err


def test_posterior_with_a_bad_world_fails_with_the_message(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = tmp_path / 'log.jsonl'
    log.write_text('', encoding='utf-8')
    assert main(['posterior', '--world', 'nowhere', '--observations', str(log)]) == 1
    assert 'nowhere: no such file and not a built-in world' in capsys.readouterr().err


def test_world_show_prints_the_world_and_its_truth(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(['world', 'show', 'drawer_with_lock']) == 0
    out = capsys.readouterr().out
    assert 'name: drawer_with_lock' in out and '#   drawer <- key' in out and '#   key <- independent' in out


def test_world_generate_writes_the_random_environment(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / 'random.yaml'
    assert main(['world', 'generate', '--seed', '12', '--output', str(path)]) == 0
    assert load_world(path) == random_environment(12)
    assert main(['world', 'generate', '--seed', '12', '--objects', '0']) == 1
    assert 'objects: need a positive integer' in capsys.readouterr().err


def test_segmentations_file_round_trips_and_names_the_file_on_errors(tmp_path: Path) -> None:
    path = tmp_path / 'SEG.json'
    write_segmentations(path, {'key': key_segmentation()})
    loaded = read_segmentations(path)
    np.testing.assert_array_equal(loaded['key'].border_probability, key_segmentation().border_probability)
    path.write_text('{"key": {"lower": 0.0}}', encoding='utf-8')
    with pytest.raises(SegmentationError, match=r"SEG\.json: segmentation of key: missing key 'upper'"):
        read_segmentations(path)
    path.write_text('[1]', encoding='utf-8')
    with pytest.raises(SegmentationError, match=r'SEG\.json: expected a JSON object of joint name'):
        read_segmentations(path)
    path.write_text('{"key": 3}', encoding='utf-8')
    with pytest.raises(SegmentationError, match=r'SEG\.json: segmentation of key: expected a JSON object'):
        read_segmentations(path)
    path.write_text('{', encoding='utf-8')
    with pytest.raises(SegmentationError, match=r'SEG\.json: not valid JSON'):
        read_segmentations(path)
    with pytest.raises(SegmentationError, match=r'missing\.json: cannot read'):
        read_segmentations(tmp_path / 'missing.json')


SAFE_OBSERVATIONS = [Observation(0, 'door', True, {'door': 0.0, 'handle': 0.0, 'dial': 0.0}, 'sim'),
                     Observation(1, 'door', False, {'door': 0.0, 'handle': 1.2, 'dial': 2.0}, 'sim')]


@pytest.mark.parametrize('max_masters', [1, 2])
def test_posterior_max_masters_prints_the_paper_one_master_model_or_pairs(
        max_masters: int, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = tmp_path / 'log.jsonl'
    append_observations(log, SAFE_OBSERVATIONS)
    assert main(['posterior', '--world', 'safe', '--observations', str(log), '--no-cpd',
                 '--max-masters', str(max_masters), '--json']) == 0
    printed = json.loads(capsys.readouterr().out)
    belief = Belief(load_world('safe'), use_changepoints=False, max_masters=max_masters)
    belief.extend(SAFE_OBSERVATIONS)
    assert printed == {'joints': belief.posteriors(), 'entropy_sum': belief.entropy_sum()}
    assert ('handle+dial' in printed['joints']['door']) == (max_masters == 2)


def test_posterior_of_a_world_that_has_none_of_the_logged_joints_is_an_error(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = tmp_path / 'log.jsonl'
    append_observations(log, OBSERVATIONS)              # drawer and key of pr2_cabinet
    assert main(['posterior', '--world', 'safe', '--observations', str(log)]) == 1
    out, err = capsys.readouterr()
    assert out == ''
    assert (f"jointdep posterior: world 'safe' (door, handle, dial) has none of the joints {log} observes "
            '(drawer): the log is of another world') in err
