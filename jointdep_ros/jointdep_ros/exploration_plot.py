"""The paper's Fig. 6 from an exploration record: P(D^j = value) of every joint over the interactions."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from jointdep_ros.errors import ExploreError

__all__ = ['plot_fig6']


def plot_fig6(record: Mapping[str, Any], path: Path) -> None:
    """One panel per joint: a line per candidate master and independence, the true value drawn bold."""
    try:
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise ExploreError(f'plotting {path} needs matplotlib: pip install matplotlib ({exc})') from exc
    beliefs = [record['initial']['belief']] + [step['belief'] for step in record['steps']]
    joints = list(record['truth'])
    columns = min(2, len(joints))
    rows = math.ceil(len(joints) / columns)
    figure, axes = plt.subplots(rows, columns, figsize=(6.0 * columns, 3.2 * rows), squeeze=False,
                                sharex=True)
    interactions = list(range(len(beliefs)))
    for panel, joint in zip(axes.flat, joints):
        truth = record['truth'][joint] or 'independent'
        for candidate in beliefs[0][joint]:
            values = [belief[joint][candidate] for belief in beliefs]
            bold = candidate == truth
            panel.plot(interactions, values, marker='o', markersize=3, linewidth=2.2 if bold else 1.0,
                       label=f'{candidate} (truth)' if bold else candidate)
        panel.set_title(f'P(D^{joint})')
        panel.set_ylim(-0.02, 1.02)
        panel.set_ylabel('probability')
        panel.legend(fontsize=7, loc='best')
        panel.grid(alpha=0.3)
    for panel in list(axes.flat)[len(joints):]:
        panel.set_visible(False)
    for panel in axes[-1]:
        panel.set_xlabel('interactions')
    figure.suptitle(f"{record['world']}: {record['strategy']}, {len(record['steps'])} actions")
    figure.tight_layout()
    try:
        figure.savefig(path, dpi=110)
    except OSError as exc:
        raise ExploreError(f'{path}: cannot write the plot: {exc}') from exc
    finally:
        plt.close(figure)
