"""The paper's Fig. 5 from `summary.json`: correct classifications and entropy sum over actions, 99 % CIs."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from jointdep_sim.experiment.errors import ExperimentError

__all__ = ['plot_fig5']

COLOURS = {'maxce': 'tab:red', 'entropy': 'tab:blue', 'random': 'tab:green', 'maxce-ce': 'tab:purple'}


def plot_fig5(summary: Mapping[str, Any], path: Path) -> None:
    """Write the two panels (upper: correct classifications, lower: entropy sum) to `path` as PNG."""
    try:
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise ExperimentError(
            f'plotting {path} needs matplotlib: pip install matplotlib ({exc})') from exc
    actions = np.arange(int(summary['actions']) + 1)
    figure, (upper, lower) = plt.subplots(2, 1, figsize=(7.0, 8.0), sharex=True)
    configurations = summary['configurations']
    offsets = np.linspace(-0.2, 0.2, max(1, len(configurations)))
    for offset, (label, data) in zip(offsets, configurations.items()):
        strategy, cpd = label[:-4], label.endswith('+cpd')
        style = {'color': COLOURS.get(strategy, 'black'), 'linestyle': '-' if cpd else '--',
                 'marker': 'o' if cpd else 's', 'markersize': 3, 'capsize': 2, 'linewidth': 1.2,
                 'label': label}
        for axes, key in ((upper, 'correct'), (lower, 'entropy')):
            mean = np.asarray(data[f'{key}_mean'])
            bounds = np.asarray(data[f'{key}_ci99'])
            axes.errorbar(actions + offset, mean, yerr=np.abs(bounds.T - mean), **style)
    upper.set_ylabel('correctly classified dependencies')
    upper.set_title(f"{summary['envs']} environments, 99 % confidence intervals of the mean")
    lower.set_ylabel('sum of entropies of all D^j [nat]')
    lower.set_xlabel('actions')
    for axes in (upper, lower):
        axes.grid(alpha=0.3)
    upper.legend(fontsize='small', ncol=2)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=120)
    plt.close(figure)
