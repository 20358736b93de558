"""`jointdep world show|generate|list`: print a world with its ground truth, write a random one, list built-ins."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from jointdep_core.errors import JointdepError
from jointdep_core.lockbox import JOINTS_RANGE, Layout, LockboxSpec, Topology, lockbox
from jointdep_core.world import builtin_names, random_environment, resolve_world, world_to_yaml


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Subcommands `show`, `generate` and `list`."""
    sub = parser.add_subparsers(dest='command', required=True)
    show = sub.add_parser('show', help='print a world file and its ground truth')
    show.add_argument('world', metavar='NAME|FILE', help='built-in world name, YAML file, random_SEED or lockbox_SEED')
    generate = sub.add_parser('generate', help='write a random environment of Tab. II objects, or a random lockbox, '
                                               'as YAML')
    which = generate.add_mutually_exclusive_group(required=True)
    which.add_argument('--seed', type=int, help='a random environment of Tab. II objects: same seed, same world')
    which.add_argument('--lockbox', type=int, metavar='SEED', help='a random lockbox: same seed, same lockbox')
    generate.add_argument('--objects', type=int, default=3, help='random environment: number of objects (default 3)')
    generate.add_argument('--joints', type=int, default=None,
                          help=f'lockbox: number of joints, {JOINTS_RANGE[0]}-{JOINTS_RANGE[1]} (default: drawn from '
                               'the seed)')
    generate.add_argument('--topology', choices=[t.value for t in Topology], default=Topology.MIXED.value,
                          help='lockbox: chain, tree (branches) or mixed (trees with AND-locks and independent '
                               'distractors; default)')
    generate.add_argument('--layout', choices=[k.value for k in Layout], default=Layout.MIXED.value,
                          help='lockbox: row (in locking order), cluster, misleading (no joint next to its master) '
                               'or mixed (one of them by the seed; default)')
    generate.add_argument('--output', '-o', metavar='FILE', help='write here instead of standard output')
    sub.add_parser('list', help='list the built-in worlds')


def main(args: argparse.Namespace) -> int:
    """0 on success, 1 when the world cannot be loaded, generated or written."""
    try:
        if args.command == 'list':
            print('\n'.join(builtin_names()))
        elif args.command == 'show':
            world = resolve_world(args.world)
            print(world_to_yaml(world), end='')
            print('# ground truth (slave <- master):')
            for joint, master in world.truth_labels().items():
                print(f'#   {joint} <- {master}')
        else:
            if args.lockbox is not None:
                spec = LockboxSpec(args.lockbox, args.joints, Topology(args.topology), Layout(args.layout))
                text = world_to_yaml(lockbox(spec))
            else:
                text = world_to_yaml(random_environment(args.seed, objects=args.objects))
            if args.output:
                Path(args.output).write_text(text, encoding='utf-8')
            else:
                print(text, end='')
    except JointdepError as exc:
        print(f'jointdep world: {exc}', file=sys.stderr)
        return 1
    except OSError as exc:
        print(f'jointdep world: cannot write {args.output}: {exc}', file=sys.stderr)
        return 1
    return 0
