"""`jointdep world show|generate|list`: print a world with its ground truth, write a random one, list built-ins."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from jointdep_core.errors import JointdepError
from jointdep_core.world import builtin_names, load_world, random_environment, world_to_yaml


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Subcommands `show`, `generate` and `list`."""
    sub = parser.add_subparsers(dest='command', required=True)
    show = sub.add_parser('show', help='print a world file and its ground truth')
    show.add_argument('world', metavar='NAME|FILE', help='built-in world name or YAML file')
    generate = sub.add_parser('generate', help='write a random environment of Tab. II objects as YAML')
    generate.add_argument('--seed', type=int, required=True, help='same seed, same world')
    generate.add_argument('--objects', type=int, default=3, help='number of objects (default 3)')
    generate.add_argument('--output', '-o', metavar='FILE', help='write here instead of standard output')
    sub.add_parser('list', help='list the built-in worlds')


def main(args: argparse.Namespace) -> int:
    """0 on success, 1 when the world cannot be loaded, generated or written."""
    try:
        if args.command == 'list':
            print('\n'.join(builtin_names()))
        elif args.command == 'show':
            world = load_world(args.world)
            print(world_to_yaml(world), end='')
            print('# ground truth (slave <- master):')
            for joint, master in world.truth_labels().items():
                print(f'#   {joint} <- {master}')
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
