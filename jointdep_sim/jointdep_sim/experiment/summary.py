"""Means and 99 % confidence intervals over environments per configuration and step, and the result table."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import stats

from jointdep_sim.experiment.errors import ExperimentError

__all__ = ['TABLE_ACTIONS', 'confidence_interval', 'markdown_table', 'summarise']

LEVEL = 0.99
TABLE_ACTIONS = (5, 10, 20, 30)


def confidence_interval(values: NDArray[np.float64], level: float = LEVEL) -> tuple[float, float]:
    """Student-t interval for the mean of `values` (one per environment); a single value gives (v, v)."""
    data = np.asarray(values, dtype=np.float64)
    if data.ndim != 1 or data.size == 0:
        raise ExperimentError(f'confidence interval: need a non-empty 1-D sample, got shape {data.shape}')
    mean = float(data.mean())
    if data.size == 1:
        return mean, mean
    half = float(stats.t.ppf(0.5 + level / 2.0, data.size - 1)) * float(data.std(ddof=1)) / math.sqrt(data.size)
    return mean - half, mean + half


def summarise(records: Iterable[Mapping[str, Any]], *, envs: Sequence[int], actions: int,
              labels: Sequence[str]) -> dict[str, Any]:
    """`summary.json`: for every configuration label, mean and CI of `correct` and `entropy_sum` per step.

    `records` are step lines of `episodes.jsonl`; only the given environments and labels are used, and
    every one of them must have all steps 0..actions.
    """
    wanted_envs = {int(env): row for row, env in enumerate(envs)}
    wanted_labels = {label: column for column, label in enumerate(labels)}
    correct = np.full((len(labels), len(envs), actions + 1), np.nan)
    entropy = np.full_like(correct, np.nan)
    for record in records:
        label, env, step = str(record['configuration']), int(record['env']), int(record['step'])
        if label in wanted_labels and env in wanted_envs and 0 <= step <= actions:
            index = (wanted_labels[label], wanted_envs[env], step)
            correct[index] = float(record['correct'])
            entropy[index] = float(record['entropy_sum'])
    missing = np.argwhere(np.isnan(correct))
    if missing.size:
        column, row, step = (int(i) for i in missing[0])
        raise ExperimentError(
            f'summary: {missing.shape[0]} missing step records, the first: configuration {labels[column]}, '
            f'env {envs[row]}, step {step}')
    configurations = {}
    for column, label in enumerate(labels):
        configurations[label] = {
            'correct_mean': [float(v) for v in correct[column].mean(axis=0)],
            'correct_ci99': [list(confidence_interval(correct[column, :, k])) for k in range(actions + 1)],
            'entropy_mean': [float(v) for v in entropy[column].mean(axis=0)],
            'entropy_ci99': [list(confidence_interval(entropy[column, :, k])) for k in range(actions + 1)],
        }
    return {'envs': len(envs), 'actions': actions, 'configurations': configurations}


def markdown_table(summary: Mapping[str, Any], columns: Sequence[int] = TABLE_ACTIONS) -> str:
    """Mean correct classifications [99 % CI] at the given action counts the run reached, and at its last."""
    actions = int(summary['actions'])
    shown = [k for k in columns if k < actions] + [actions]
    lines = ['| configuration | ' + ' | '.join(f'{k} actions' for k in shown) + ' |',
             '|---|' + '---|' * len(shown)]
    for label, data in summary['configurations'].items():
        cells = [f"{data['correct_mean'][k]:.2f} [{data['correct_ci99'][k][0]:.2f}, "
                 f"{data['correct_ci99'][k][1]:.2f}]" for k in shown]
        lines.append(f'| {label} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)
