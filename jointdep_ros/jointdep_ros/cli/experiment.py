"""`jointdep experiment`: the paper's simulation experiment (Sec. IV-B/C, Fig. 5) in one resumable batch run."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from jointdep_core.errors import JointdepError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare environments, actions, strategies, change-point settings, seed, jobs and output directory."""
    parser.add_argument('--envs', type=int, default=50,
                        help='number of random 3-object environments, seeds 0..ENVS-1 (default 50)')
    parser.add_argument('--actions', type=int, default=30, help='actions per episode (default 30)')
    parser.add_argument('--strategies', default='maxce,entropy,random',
                        help='comma-separated: maxce, entropy, random, maxce-ce (default maxce,entropy,random)')
    parser.add_argument('--cpd', choices=('both', 'on', 'off'), default='both',
                        help='with change points (on), the constant-border baseline (off), or both (default)')
    parser.add_argument('--seed', type=int, default=0, help='exploration seed (default 0)')
    parser.add_argument('--jobs', type=int, default=os.cpu_count() or 1,
                        help='parallel worker processes (default: the number of cores)')
    parser.add_argument('--out', type=Path, default=Path('experiment'),
                        help='output directory; finished episodes in it are kept and not rerun (default ./experiment)')
    parser.add_argument('--no-figure', action='store_true', help='do not write fig5.png')


def main(args: argparse.Namespace) -> int:
    """Run, print the Markdown table of correct classifications and the time spent; errors exit 1."""
    from jointdep_sim.experiment.configuration import parse_configurations
    from jointdep_sim.experiment.runner import run_experiment
    from jointdep_sim.experiment.summary import markdown_table

    try:
        if args.envs < 1:
            raise JointdepError(f'--envs: need at least 1, got {args.envs}')
        strategies = [name.strip() for name in args.strategies.split(',') if name.strip()]
        configurations = parse_configurations(strategies, args.cpd)
        result = run_experiment(out=args.out, envs=range(args.envs), configurations=configurations,
                                seed=args.seed, actions=args.actions, jobs=args.jobs,
                                progress=sys.stderr, figure=not args.no_figure)
    except JointdepError as exc:
        print(f'jointdep experiment: {exc}', file=sys.stderr)
        return 1
    print(markdown_table(result.summary))
    phases = ', '.join(f'{phase} {seconds:.1f} s' for phase, seconds in sorted(result.seconds.items()))
    print(f'\n{result.new_episodes} new episodes in {result.wall_seconds:.1f} s wall time '
          f'with {args.jobs} jobs; worker time over all episodes in {args.out}: {phases or "none"}',
          file=sys.stderr)
    return 0
