"""Means and 99 % confidence intervals over environments per configuration and step, and the result table."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray
from jointdep_core.measures import solved_at
from scipy import stats

from jointdep_sim.experiment.errors import ExperimentError

__all__ = ['MEASURES', 'MIN_INTERVAL_ENVS', 'TABLE_ACTIONS', 'confidence_interval', 'markdown_table', 'summarise']

LEVEL = 0.99
TABLE_ACTIONS = (5, 10, 20, 30)
MIN_INTERVAL_ENVS = 3     # fewer environments give no interval worth printing (t with one or two degrees)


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


# step-line measures summarised when every record has them (mean and CI per step), beside `correct`
MEASURES = {'entropy_sum': 'entropy', 'kl_sum': 'kl', 'opened': 'opened'}


def summarise(records: Iterable[Mapping[str, Any]], *, envs: Sequence[int], actions: int,
              labels: Sequence[str]) -> dict[str, Any]:
    """`summary.json`: for every configuration label, mean and CI of `correct`, `entropy_sum` and (when the
    records hold them) the share of joints correct, `kl_sum` and `opened` per step, and when all were correct.

    `records` are step lines of `episodes.jsonl`; only the given environments and labels are used, and
    every one of them must have all steps 0..actions. `solved` counts the episodes in which every joint
    was correct at some step; `solved_at_mean` is the mean first such step over them (None: none).
    """
    wanted_envs = {int(env): row for row, env in enumerate(envs)}
    wanted_labels = {label: column for column, label in enumerate(labels)}
    keys = ('correct', 'joints', *MEASURES)
    table = {key: np.full((len(labels), len(envs), actions + 1), np.nan) for key in keys}
    for record in records:
        label, env, step = str(record['configuration']), int(record['env']), int(record['step'])
        if label in wanted_labels and env in wanted_envs and 0 <= step <= actions:
            index = (wanted_labels[label], wanted_envs[env], step)
            for key in keys:
                if record.get(key) is not None:
                    table[key][index] = float(record[key])
    correct = table['correct']
    missing = np.argwhere(np.isnan(correct) | np.isnan(table['entropy_sum']))
    if missing.size:
        column, row, step = (int(i) for i in missing[0])
        raise ExperimentError(
            f'summary: {missing.shape[0]} missing step records, the first: configuration {labels[column]}, '
            f'env {envs[row]}, step {step}')
    configurations = {}
    for column, label in enumerate(labels):
        data: dict[str, Any] = {}
        series = {'correct': correct[column]}
        if not np.isnan(table['joints'][column]).any():
            series['fraction'] = correct[column] / table['joints'][column]
        series |= {name: table[key][column] for key, name in MEASURES.items()
                   if not np.isnan(table[key][column]).any()}
        for name, values in series.items():
            data[f'{name}_mean'] = [float(v) for v in values.mean(axis=0)]
            data[f'{name}_ci99'] = [list(confidence_interval(values[:, k])) for k in range(actions + 1)]
        if 'fraction' in series:
            firsts = [solved_at([int(c) for c in correct[column, row]], int(table['joints'][column, row, 0]))
                      for row in range(len(envs))]
            reached = [first for first in firsts if first is not None]
            data['solved'] = len(reached)
            data['solved_at_mean'] = float(np.mean(reached)) if reached else None
        configurations[label] = data
    joints = table['joints'][~np.isnan(table['joints'])]
    return {'envs': len(envs), 'actions': actions, 'joints': int(joints.max()) if joints.size else None,
            'configurations': configurations}


def markdown_table(summary: Mapping[str, Any], columns: Sequence[int] = TABLE_ACTIONS, *,
                   measure: str = 'correct') -> str:
    """Mean `measure` (`correct`, `fraction`, `kl`, `opened`) [99 % CI] at the action counts the run reached,
    and at its last; intervals are left out below MIN_INTERVAL_ENVS environments (too few to estimate one)."""
    actions = int(summary['actions'])
    shown = [k for k in columns if k < actions] + [actions]
    lines = ['| configuration | ' + ' | '.join(f'{k} actions' for k in shown) + ' |',
             '|---|' + '---|' * len(shown)]
    with_interval = int(summary['envs']) >= MIN_INTERVAL_ENVS
    for label, data in summary['configurations'].items():
        if f'{measure}_mean' not in data:
            continue
        means, bounds = data[f'{measure}_mean'], data[f'{measure}_ci99']
        cells = [f'{means[k]:.2f}' + (f' [{bounds[k][0]:.2f}, {bounds[k][1]:.2f}]' if with_interval else '')
                 for k in shown]
        lines.append(f'| {label} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)
