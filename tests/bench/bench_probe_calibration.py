"""Calibration of the probe's defaults: agreement with the ground truth per Tab. II object, its confidence, its time.

Run: python tests/bench/bench_probe_calibration.py [CONFIGURATIONS_PER_WORLD]  (prints a Markdown table).
Every joint of each world is probed at random configurations away from the lock-window ends (2 deg /
5 mm) plus both all-lower and all-upper configurations, on the pybullet simulation in-process.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'sim'))

from jointdep_core.probe import ProbeDecision  # noqa: E402
from jointdep_core.world import load_world  # noqa: E402
from test_probe_simulation import TAB2, _probe_all, away_from_edges  # noqa: E402


def main(per_world: int) -> None:
    """Print one row per world."""
    print('| world | probes | agree | disagreements (p_wrong) | p_wrong of agreements | simulated s (max) | '
          'largest displacement left |')
    print('|---|---|---|---|---|---|---|')
    for name in TAB2:
        world = load_world(name)
        configs = away_from_edges(world, np.random.default_rng(11), per_world)
        configs += [{j.name: j.lower for j in world.joints}, {j.name: j.upper for j in world.joints}]
        results = _probe_all(world, configs)
        decided = [(truth, o) for _, truth, o, _ in results if isinstance(o, ProbeDecision)]
        failed = len(results) - len(decided)
        wrong = [o.p_wrong for truth, o in decided if truth != o.locked]
        right = [o.p_wrong for truth, o in decided if truth == o.locked]
        seconds = [o.seconds for _, o in decided]
        left = max(moved for *_, moved in results)
        print(f'| {name} | {len(results)} ({failed} failed) | {100.0 * len(right) / len(results):.1f} % | '
              f'{len(wrong)} ({", ".join(f"{p:.2f}" for p in wrong) or "-"}) | '
              f'{min(right):.3f}-{max(right):.3f} | {np.mean(seconds):.2f} ({max(seconds):.2f}) | {left:.1e} |')


if __name__ == '__main__':
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100)
