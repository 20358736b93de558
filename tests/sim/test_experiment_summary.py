"""Summary statistics of the batch experiment: Student-t intervals, missing episodes, the result table."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from jointdep_sim.experiment.errors import ExperimentError
from jointdep_sim.experiment.summary import confidence_interval, markdown_table, summarise


def test_interval_is_the_hand_computed_student_t_interval() -> None:
    values = np.array([3.0, 4.0, 6.0, 5.0])
    # mean 4.5, sample std sqrt(5/3), t_{0.995, 3} = 5.840909309733349
    half = 5.840909309733349 * np.sqrt(5.0 / 3.0) / 2.0
    np.testing.assert_allclose(confidence_interval(values), (4.5 - half, 4.5 + half), rtol=1e-12)


def test_interval_of_identical_values_or_one_value_is_the_value() -> None:
    assert confidence_interval(np.array([3.0, 3.0, 3.0])) == (3.0, 3.0)
    assert confidence_interval(np.array([2.5])) == (2.5, 2.5)


def test_interval_of_no_values_is_refused() -> None:
    with pytest.raises(ExperimentError, match=r'need a non-empty 1-D sample, got shape \(0,\)'):
        confidence_interval(np.array([]))


def _records(envs: int, actions: int) -> list[dict[str, Any]]:
    return [{'configuration': 'maxce+cpd', 'env': env, 'step': step, 'correct': 3 + (env + step) % 2,
             'entropy_sum': 1.0 + env} for env in range(envs) for step in range(actions + 1)]


def test_summary_has_one_entry_per_step_and_ignores_other_runs() -> None:
    records = _records(2, 3) + [{'configuration': 'random-cpd', 'env': 0, 'step': 0, 'correct': 6,
                                 'entropy_sum': 0.0}]
    summary = summarise(records, envs=[0, 1], actions=3, labels=['maxce+cpd'])
    data = summary['configurations']['maxce+cpd']
    assert summary['envs'] == 2 and summary['actions'] == 3 and list(summary['configurations']) == ['maxce+cpd']
    assert data['correct_mean'] == [3.5, 3.5, 3.5, 3.5]
    assert data['entropy_mean'] == [1.5, 1.5, 1.5, 1.5]
    assert len(data['correct_ci99']) == len(data['entropy_ci99']) == 4


def test_summary_names_the_first_missing_step() -> None:
    records = [r for r in _records(2, 3) if not (r['env'] == 1 and r['step'] == 2)]
    with pytest.raises(ExperimentError, match=r'1 missing step records, the first: configuration maxce\+cpd, '
                                              r'env 1, step 2'):
        summarise(records, envs=[0, 1], actions=3, labels=['maxce+cpd'])


def test_table_has_the_issues_columns_for_a_full_run() -> None:
    summary = summarise(_records(3, 30), envs=[0, 1, 2], actions=30, labels=['maxce+cpd'])
    lines = markdown_table(summary).splitlines()
    assert lines[0] == '| configuration | 5 actions | 10 actions | 20 actions | 30 actions |'
    assert lines[2].startswith('| maxce+cpd | 3.67 [')      # step 5: 4, 3 and 4 correct
    assert lines[2].count('[') == 4


def test_table_of_fewer_than_three_environments_shows_means_without_intervals() -> None:
    summary = summarise(_records(2, 30), envs=[0, 1], actions=30, labels=['maxce+cpd'])
    assert markdown_table(summary).splitlines()[2] == '| maxce+cpd | 3.50 | 3.50 | 3.50 | 3.50 |'


def _lockbox_records() -> list[dict[str, Any]]:
    # env 0 (4 joints) all correct from step 2; env 1 (5 joints) never; env 2 (4 joints) at step 3
    correct = {0: [1, 2, 4, 4], 1: [1, 2, 3, 4], 2: [0, 1, 2, 4]}
    joints = {0: 4, 1: 5, 2: 4}
    return [{'configuration': 'maxce+cpd', 'env': env, 'step': step, 'correct': correct[env][step],
             'joints': joints[env], 'entropy_sum': 1.0, 'kl_sum': 2.0 * (3 - step), 'opened': step + 1}
            for env in range(3) for step in range(4)]


def test_summary_of_lockbox_records_has_the_share_correct_kl_opened_and_when_all_were_correct() -> None:
    data = summarise(_lockbox_records(), envs=[0, 1, 2], actions=3, labels=['maxce+cpd'])['configurations']['maxce+cpd']
    np.testing.assert_allclose(data['fraction_mean'], [(0.25 + 0.2 + 0.0) / 3, (0.5 + 0.4 + 0.25) / 3,
                                                       (1.0 + 0.6 + 0.5) / 3, (1.0 + 0.8 + 1.0) / 3])
    assert data['kl_mean'] == [6.0, 4.0, 2.0, 0.0]
    assert data['opened_mean'] == [1.0, 2.0, 3.0, 4.0]
    assert data['solved'] == 2 and data['solved_at_mean'] == 2.5
    assert markdown_table(summarise(_lockbox_records(), envs=[0, 1, 2], actions=3, labels=['maxce+cpd']),
                          measure='opened').splitlines()[2].startswith('| maxce+cpd | 4.00 [')
