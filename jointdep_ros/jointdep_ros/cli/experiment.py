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
    parser.add_argument('--lockboxes', type=int, metavar='K',
                        help='run K random lockboxes (seeds FIRST_ENV..FIRST_ENV+K-1) instead of the random '
                             'environments; see --joints, --topology, --layout')
    parser.add_argument('--joints', default='4-12', metavar='N|A-B',
                        help='lockboxes: joints per lockbox, a number or a range drawn from per seed (default 4-12)')
    parser.add_argument('--topology', choices=('chain', 'tree', 'mixed'), default='mixed',
                        help='lockboxes: chain, tree (branches) or mixed (trees with AND-locks and distractors; '
                             'default)')
    parser.add_argument('--layout', choices=('row', 'cluster', 'misleading', 'mixed'), default='mixed',
                        help='lockboxes: row (in locking order), cluster, misleading (no joint next to its master) or '
                             'mixed (one of them per seed; default)')
    parser.add_argument('--runner', choices=('batch', 'graph'), default='batch',
                        help='batch: the explorer in-process on the simulation; graph: each episode through the '
                             'node graph (processes, DDS, simulated time)')
    parser.add_argument('--max-masters', type=int, choices=(1, 2), default=2,
                        help="largest master set of a hypothesis: 1 = the paper's model, 2 = pairs too (default)")
    parser.add_argument('--rate', type=float, default=10.0,
                        help='graph runner: simulated seconds per wall second (default 10)')
    parser.add_argument('--actions', type=int, default=30, help='actions per episode (default 30)')
    parser.add_argument('--strategies', default='maxce,entropy,random',
                        help='comma-separated: maxce, entropy, random, maxce-ce, maxce-plan (default '
                             'maxce,entropy,random)')
    parser.add_argument('--cpd', choices=('both', 'on', 'off'), default='both',
                        help='with change points (on), the constant-border baseline (off), or both (default)')
    parser.add_argument('--seed', type=int, default=0, help='exploration seed (default 0)')
    parser.add_argument('--jobs', type=int, default=None,
                        help='parallel worker processes (default: the number of cores; 1 for the graph runner)')
    parser.add_argument('--cluster', metavar='ADDRESS',
                        help='run the episodes as Ray tasks on the Ray cluster at ADDRESS (host:port, or auto), or '
                             'on a Ray instance started here for the run (local; --jobs CPUs); --jobs is then the '
                             'number of episodes in flight (default: all); see docs/cluster.md')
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

    from jointdep_core.lockbox import Layout, Topology
    from jointdep_core.world import load_world
    from jointdep_ros.graph_episode import run_graph_episode
    from jointdep_sim.experiment.cluster import LOCAL
    from jointdep_sim.experiment.configuration import OracleKind, OracleSettings, parse_configurations
    from jointdep_sim.experiment.environments import Lockboxes, OneWorld, RandomEnvironments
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
        if args.world and args.lockboxes is not None:
            raise JointdepError('--world and --lockboxes: choose one')
        count = args.envs
        if args.lockboxes is not None:
            low, _, high = args.joints.partition('-')
            try:
                joints = (int(low), int(high or low))
            except ValueError:
                raise JointdepError(f'--joints: need N or A-B, got {args.joints!r}') from None
            environments = Lockboxes(joints, Topology(args.topology), Layout(args.layout))
            count = args.lockboxes
        else:
            environments = OneWorld(load_world(args.world)) if args.world else RandomEnvironments()
        if count < 1:
            raise JointdepError(f'--lockboxes: need at least 1, got {count}')
        if args.cluster not in (None, LOCAL) and args.jobs is None:
            jobs = count * len(configurations)
        oracle = OracleSettings(OracleKind(args.oracle), args.answer_noise, args.noise_model == 'on')
        if args.runner == 'graph' and not oracle.default:
            raise JointdepError('--oracle probe and --answer-noise run with the batch runner only '
                                '(the graph runs the probe with `jointdep explore --oracle probe`)')
        episode = (partial(run_graph_episode, rate=args.rate) if args.runner == 'graph'
                   else partial(run_episode, oracle=oracle) if not oracle.default else run_episode)
        runner = f'{args.runner}, {oracle.label}' if oracle.label else args.runner
        result = run_experiment(out=args.out, envs=range(args.first_env, args.first_env + count),
                                configurations=configurations, seed=args.seed, actions=args.actions, jobs=jobs,
                                progress=sys.stderr, figure=not args.no_figure, environments=environments,
                                runner=runner, episode=episode, max_masters=args.max_masters,
                                cluster=args.cluster)
    except JointdepError as exc:
        print(f'jointdep experiment: {exc}', file=sys.stderr)
        return 1
    print(markdown_table(result.summary))
    if args.lockboxes is not None:
        for measure, title in (('fraction', 'share of joints correct'), ('kl', 'KL(truth || posterior) [nat]'),
                               ('opened', 'joints opened')):
            print(f'\n{title}:\n{markdown_table(result.summary, measure=measure)}')
        print('\nall joints correct: ' + ', '.join(
            f"{label} in {data['solved']} of {result.summary['envs']}"
            + (f" (on average at action {data['solved_at_mean']:.1f})" if data['solved_at_mean'] is not None else '')
            for label, data in result.summary['configurations'].items()))
    if not args.no_figure:
        print(f'figure: {args.out / "fig5.png"}', file=sys.stderr)
    phases = ', '.join(f'{phase} {seconds:.1f} s' for phase, seconds in sorted(result.seconds.items()))
    where = f' on Ray at {args.cluster}' if args.cluster else ''
    print(f'\n{result.new_episodes} new episodes in {result.wall_seconds:.1f} s wall time '
          f'with {jobs} jobs{where}; worker time over all episodes in {args.out}: {phases or "none"}',
          file=sys.stderr)
    return 0
