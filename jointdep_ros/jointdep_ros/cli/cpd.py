"""`jointdep cpd PROFILE.csv`: change points of one recorded motion, in time and in joint space (paper Fig. 3-4)."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from jointdep_core.changepoint import (ChangePointError, MotionChanges, MotionProfile, SegmentationBuilder,
                                       detect_motion, read_profile_csv)
from jointdep_core.changepoint.learner import EXPECTED_BINS_PER_SEGMENT, NOISE_FLOOR
from jointdep_core.errors import JointdepError
from jointdep_core.segments import Segmentation


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the profile, the outputs and the detector settings."""
    parser.add_argument('profile', type=Path, help='CSV with the header t,position,velocity,force')
    parser.add_argument('--joint', help='joint name in the JSON output (default: the file name without suffix)')
    parser.add_argument('--json', type=Path, metavar='OUT', help='write the segmentation as SEG.json {joint: {...}}')
    parser.add_argument('--plot', type=Path, metavar='OUT.png', help='plot the Fig. 3 panels and Fig. 4 borders')
    parser.add_argument('--lower', type=float, help='lower joint limit (default: smallest position)')
    parser.add_argument('--upper', type=float, help='upper joint limit (default: largest position)')
    parser.add_argument('--bin-width', type=float, default=math.radians(1.0),
                        help='bin width in m or rad (default: 1 degree; use 0.005 for a prismatic joint)')
    parser.add_argument('--prior', type=float, default=0.0, help='border probability of bins no sample fell in')
    parser.add_argument('--mass', type=float, default=0.0, help='effective mass (kg) or inertia (kg m^2) for eq. 10')
    parser.add_argument('--min-speed', type=float, default=1e-3, help='slower intervals are dropped (m/s or rad/s)')
    parser.add_argument('--expected-length', type=float,
                        help='prior mean segment length (default: 30 bins, or 100 samples with --per-sample)')
    parser.add_argument('--per-sample', action='store_true',
                        help='detect on every sample (eq. 7 literally) instead of once per bin traversal as cpd_node '
                             'does; at 1 kHz this averages a sharp border down to ~1/(samples per bin)')
    parser.add_argument('--truncation', type=float, default=1e-3, help='pruning threshold (0: exact, O(n^2))')


def main(args: argparse.Namespace) -> int:
    """Detect, print the change points in joint space, write JSON and the plot if asked."""
    try:
        profile = read_profile_csv(args.profile)
        lower = float(np.nanmin(profile.position)) if args.lower is None else args.lower
        upper = float(np.nanmax(profile.position)) if args.upper is None else args.upper
        if args.per_sample:
            changes = detect_motion(profile.t, profile.position, profile.velocity, profile.force, mass=args.mass,
                                    min_speed=args.min_speed, expected_length=args.expected_length or 100.0,
                                    truncation=args.truncation)
        else:
            changes = detect_motion(profile.t, profile.position, profile.velocity, profile.force, mass=args.mass,
                                    min_speed=args.min_speed, truncation=args.truncation,
                                    expected_length=args.expected_length or EXPECTED_BINS_PER_SEGMENT,
                                    bins=(lower, args.bin_width), noise_floor=NOISE_FLOOR)
        joint = args.joint or args.profile.stem
        if upper <= lower:
            raise ChangePointError(f'joint range [{lower}, {upper}] is empty: pass --lower and --upper')
        builder = SegmentationBuilder(joint, lower, upper, bin_width=args.bin_width, prior=args.prior)
        builder.add_motion(changes.position, changes.change_probability)
        segmentation = builder.segmentation()
        if args.json is not None:
            _write_json(args.json, segmentation)
        if args.plot is not None:
            _plot(args.plot, profile, changes, segmentation)
    except (JointdepError, OSError) as exc:
        print(f'jointdep cpd: {exc}', file=sys.stderr)
        return 1
    _report(joint, changes, segmentation, 'moving intervals' if args.per_sample else 'bin traversals')
    return 0


def _report(joint: str, changes: MotionChanges, segmentation: Segmentation, unit: str) -> None:
    print(f'{joint}: {changes.friction.shape[0]} {unit} '
          f'({changes.dropped_nonfinite} non-finite samples, {changes.dropped_still} still intervals left out), '
          f'{changes.change_points.shape[0]} change points')
    bins = segmentation.bin_of(changes.position[changes.change_points]) if changes.change_points.size else []
    for index, q in zip(changes.change_points, bins, strict=True):
        window = changes.change_probability[max(0, index - 2):index + 3].sum()
        print(f'  t={changes.t[index]:.4f} s  position={changes.position[index]:.5f}  bin={int(q)}  '
              f'P(change)={changes.change_probability[index]:.3f}  P(within 2 samples)={min(window, 1.0):.3f}  '
              f'border={segmentation.border_probability[q]:.3f}')


def _write_json(path: Path, segmentation: Segmentation) -> None:
    document: dict[str, Any] = {segmentation.joint: segmentation.to_dict()}
    path.write_text(json.dumps(document, indent=1) + '\n', encoding='utf-8')


def _plot(path: Path, profile: MotionProfile, changes: MotionChanges, segmentation: Segmentation) -> None:
    try:
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise ChangePointError(f'--plot needs matplotlib (pip install matplotlib): {exc}') from exc
    figure, axes = plt.subplots(5, 1, figsize=(8, 11), constrained_layout=True)
    panels = [(profile.t, profile.position, 'position'), (profile.t, profile.force, 'force'),
              (changes.t, changes.friction, 'virtual friction'), (changes.t, changes.change_probability, 'P(change)')]
    for axis, (x, y, label) in zip(axes[:4], panels, strict=True):
        axis.plot(x, y, linewidth=0.8)
        axis.set_ylabel(label)
        axis.set_xlabel('t [s]')
    centres = segmentation.lower + (0.5 + np.arange(segmentation.bins)) * segmentation.bin_width
    axes[4].bar(centres, segmentation.border_probability, width=segmentation.bin_width)
    axes[4].set_ylabel('border probability')
    axes[4].set_xlabel(f'{segmentation.joint} position')
    figure.savefig(path, dpi=100)
    plt.close(figure)
