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
    summary = summarise(_records(2, 30), envs=[0, 1], actions=30, labels=['maxce+cpd'])
    lines = markdown_table(summary).splitlines()
    assert lines[0] == '| configuration | 5 actions | 10 actions | 20 actions | 30 actions |'
    assert lines[2].startswith('| maxce+cpd | 3.50 [')
    assert lines[2].count('[') == 4
