"""`jointdep experiment`: the paper's simulation experiment (Sec. IV-B/C, Fig. 5) in one resumable batch run."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from jointdep_core.errors import JointdepError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare environments, actions, strategies, change-point settings, seed, jobs and output directory."""
    parser.add_argument('--envs', '--seeds', type=int, default=50, dest='envs',
                        help='number of random 3-object environments, FIRST_ENV..FIRST_ENV+ENVS-1 (default 50); '
                             'with --world, the number of episodes (simulation seeds) of that world')
    parser.add_argument('--first-env', type=int, default=0, help='first environment (or episode) index (default 0)')
    parser.add_argument('--world', help='one world (built-in name or YAML file) for every episode instead of the '
                                        'random environments')
    parser.add_argument('--runner', choices=('batch', 'graph'), default='batch',
                        help='batch: the explorer in-process on the simulation; graph: each episode through the '
                             'node graph (processes, DDS, simulated time)')
    parser.add_argument('--max-masters', type=int, choices=(1, 2), default=2,
                        help="largest master set of a hypothesis: 1 = the paper's model, 2 = pairs too (default)")
    parser.add_argument('--rate', type=float, default=10.0,
                        help='graph runner: simulated seconds per wall second (default 10)')
    parser.add_argument('--actions', type=int, default=30, help='actions per episode (default 30)')
    parser.add_argument('--strategies', default='maxce,entropy,random',
                        help='comma-separated: maxce, entropy, random, maxce-ce (default maxce,entropy,random)')
    parser.add_argument('--cpd', choices=('both', 'on', 'off'), default='both',
                        help='with change points (on), the constant-border baseline (off), or both (default)')
    parser.add_argument('--seed', type=int, default=0, help='exploration seed (default 0)')
    parser.add_argument('--jobs', type=int, default=None,
                        help='parallel worker processes (default: the number of cores; 1 for the graph runner)')
    parser.add_argument('--out', type=Path, default=Path('experiment'),
                        help='output directory; finished episodes in it are kept and not rerun (default ./experiment)')
    parser.add_argument('--no-figure', action='store_true', help='do not write fig5.png')
    parser.add_argument('--oracle', choices=('sim', 'probe'), default='sim',
                        help="batch runner: who answers the queries: the simulator's ground truth (sim, default) "
                             'or the probe (a small force-limited push of the joint, see docs/extensions.md "A '
                             'probing oracle")')
    parser.add_argument('--answer-noise', type=float, default=0.0, metavar='P',
                        help='batch runner: flip each answer with probability P in [0, 0.5) (default 0), from a '
                             'generator seeded by the episode')
    parser.add_argument('--noise-model', choices=('on', 'off'), default='on',
                        help='on: every answer tells the belief its probability of being wrong (P, combined with '
                             "the probe's own); off: the belief trusts the answers as before (default on)")


def main(args: argparse.Namespace) -> int:
    """Run, print the Markdown table of correct classifications and the time spent; errors exit 1."""
    from functools import partial

    from jointdep_core.world import load_world
    from jointdep_ros.graph_episode import run_graph_episode
    from jointdep_sim.experiment.configuration import OracleKind, OracleSettings, parse_configurations
    from jointdep_sim.experiment.episode import run_episode
    from jointdep_sim.experiment.runner import run_experiment
    from jointdep_sim.experiment.summary import markdown_table

    jobs = args.jobs if args.jobs is not None else (1 if args.runner == 'graph' else os.cpu_count() or 1)
    try:
        if args.envs < 1 or args.first_env < 0:
            raise JointdepError(f'--envs: need at least 1 and --first-env >= 0, got {args.envs} and {args.first_env}')
        if not args.rate > 0:
            raise JointdepError(f'--rate: need a value > 0, got {args.rate}')
        strategies = [name.strip() for name in args.strategies.split(',') if name.strip()]
        configurations = parse_configurations(strategies, args.cpd)
        world = load_world(args.world) if args.world else None
        oracle = OracleSettings(OracleKind(args.oracle), args.answer_noise, args.noise_model == 'on')
        if args.runner == 'graph' and not oracle.default:
            raise JointdepError('--oracle probe and --answer-noise run with the batch runner only '
                                '(the graph runs the probe with `jointdep explore --oracle probe`)')
        episode = (partial(run_graph_episode, rate=args.rate) if args.runner == 'graph'
                   else partial(run_episode, oracle=oracle) if not oracle.default else run_episode)
        runner = f'{args.runner}, {oracle.label}' if oracle.label else args.runner
        result = run_experiment(out=args.out, envs=range(args.first_env, args.first_env + args.envs),
                                configurations=configurations, seed=args.seed, actions=args.actions, jobs=jobs,
                                progress=sys.stderr, figure=not args.no_figure, world=world, runner=runner,
                                episode=episode, max_masters=args.max_masters)
    except JointdepError as exc:
        print(f'jointdep experiment: {exc}', file=sys.stderr)
        return 1
    print(markdown_table(result.summary))
    phases = ', '.join(f'{phase} {seconds:.1f} s' for phase, seconds in sorted(result.seconds.items()))
    print(f'\n{result.new_episodes} new episodes in {result.wall_seconds:.1f} s wall time '
          f'with {jobs} jobs; worker time over all episodes in {args.out}: {phases or "none"}',
          file=sys.stderr)
    return 0
