"""The paper's Fig. 5 from `summary.json`: correct classifications, entropy sum (and lockbox measures), 99 % CIs."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from jointdep_sim.experiment.errors import ExperimentError
from jointdep_sim.experiment.summary import MIN_INTERVAL_ENVS

__all__ = ['plot_fig5']

COLOURS = {'maxce': 'tab:red', 'entropy': 'tab:blue', 'random': 'tab:green', 'maxce-ce': 'tab:purple'}


PANELS = (('correct', 'correctly classified dependencies'), ('entropy', 'sum of entropies of all D^j [nat]'),
          ('kl', 'KL(truth || posterior), summed [nat]'), ('opened', 'joints moved at least once'))


def plot_fig5(summary: Mapping[str, Any], path: Path) -> None:
    """Write one panel per measure in the summary (correct classifications, entropy sum and, for runs that
    hold them, KL from the truth and joints opened) to `path` as PNG; error bars only from 3 environments on."""
    try:
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise ExperimentError(
            f'plotting {path} needs matplotlib: pip install matplotlib ({exc})') from exc
    actions = np.arange(int(summary['actions']) + 1)
    configurations = summary['configurations']
    first = next(iter(configurations.values()), {})
    panels = [(key, text) for key, text in PANELS if f'{key}_mean' in first]
    figure, axes_list = plt.subplots(len(panels), 1, figsize=(7.0, 4.0 * len(panels)), sharex=True, squeeze=False)
    offsets = np.linspace(-0.2, 0.2, max(1, len(configurations)))
    intervals = int(summary['envs']) >= MIN_INTERVAL_ENVS
    for offset, (label, data) in zip(offsets, configurations.items()):
        strategy, cpd = label[:-4], label.endswith('+cpd')
        style = {'color': COLOURS.get(strategy, 'black'), 'linestyle': '-' if cpd else '--',
                 'marker': 'o' if cpd else 's', 'markersize': 3, 'linewidth': 1.2, 'label': label}
        for axes, (key, _) in zip(axes_list[:, 0], panels):
            mean = np.asarray(data[f'{key}_mean'])
            bounds = np.asarray(data[f'{key}_ci99'])
            if intervals:
                axes.errorbar(actions + offset, mean, yerr=np.abs(bounds.T - mean), capsize=2, **style)
            else:
                axes.plot(actions + offset, mean, **style)
    joints = summary.get('joints')
    for axes, (key, text) in zip(axes_list[:, 0], panels):
        axes.set_ylabel(text)
        axes.grid(alpha=0.3)
        if key in ('correct', 'opened') and joints:
            axes.set_ylim(0.0, float(joints) + 0.2)
        elif key in ('entropy', 'kl'):
            axes.set_ylim(bottom=0.0)
    top = axes_list[0, 0]
    top.set_title(f"{summary['envs']} environments" + (', 99 % confidence intervals of the mean' if intervals
                                                        else ' (too few for intervals)'))
    axes_list[-1, 0].set_xlabel('actions')
    top.legend(fontsize='small', ncol=2)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=120)
    plt.close(figure)
