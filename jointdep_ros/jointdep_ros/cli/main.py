"""Entry point of the `jointdep` command: lists the verbs and hands over to the chosen one.

Each verb lives in its own module of `jointdep_ros.cli` with `add_arguments(parser)` and
`main(args) -> int`; modules are imported only when their verb runs, so `jointdep --help`
and light verbs start fast.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
from collections.abc import Sequence

from jointdep_node import interrupts

# verb -> (module, one-line help). Keep sorted by verb.
VERBS: dict[str, tuple[str, str]] = {
    'bag': ('jointdep_ros.cli.bag', 'record, play and inspect rosbag2 bags (what `ros2 bag` does)'),
    'belief': ('jointdep_ros.cli.belief', 'print the published dependency belief as a table (--watch: every change)'),
    'cpd': ('jointdep_ros.cli.cpd', 'change points of a motion profile CSV, in time and joint space (SEG.json)'),
    'experiment': ('jointdep_ros.cli.experiment', "the paper's simulation experiment (Fig. 5), resumable batch run"),
    'explore': ('jointdep_ros.cli.explore', 'explore a world with the node graph on the fake PR2, print the result'),
    'oracle': ('jointdep_ros.cli.oracle', 'ask the locking-state oracle (query JOINT) or run it (serve)'),
    'posterior': ('jointdep_ros.cli.posterior', 'dependency posterior of a world from an observation log'),
    'replay': ('jointdep_ros.cli.replay', 'replay a bag into new cpd_node and belief_node, print the belief reached'),
    'reset': ('jointdep_ros.cli.reset', "start a running graph's exploration over (belief_node archives its log)"),
    'run': ('jointdep_ros.cli.run', 'run an executable of a package (what `ros2 run` does)'),
    'world': ('jointdep_ros.cli.world', 'show a world and its ground truth, generate a random one, list built-ins'),
}


def _usage() -> str:
    width = max(len(verb) for verb in VERBS)
    lines = ['usage: jointdep VERB [ARGS...]', '', 'verbs:']
    lines += [f'  {verb:<{width}}  {text}' for verb, (_, text) in sorted(VERBS.items())]
    lines += ['', 'Run `jointdep VERB --help` for the arguments of a verb.']
    return '\n'.join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Dispatch `jointdep VERB ...` and return the verb's exit status."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ('-h', '--help'):
        print(_usage())
        return 0 if args else 2
    verb, rest = args[0], args[1:]
    if verb not in VERBS:
        print(f"jointdep: unknown verb '{verb}'; verbs: {', '.join(sorted(VERBS))}", file=sys.stderr)
        return 2
    # A shell that starts us in the background leaves SIGINT ignored; every verb promises Ctrl-C, as a
    # KeyboardInterrupt raised between two rclpy calls (jointdep_node.interrupts), never inside one.
    interrupts.install()
    module_name, text = VERBS[verb]
    module = importlib.import_module(module_name)
    parser = argparse.ArgumentParser(prog=f'jointdep {verb}', description=text)
    module.add_arguments(parser)
    try:
        code = int(module.main(parser.parse_args(rest)))
    except KeyboardInterrupt:
        code = 130
    # the verb is over: a Ctrl-C from now on (the second of two presses) finds nothing to stop, and raised
    # during the interpreter's exit it would print a KeyboardInterrupt traceback
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    return code


if __name__ == '__main__':
    sys.exit(main())
