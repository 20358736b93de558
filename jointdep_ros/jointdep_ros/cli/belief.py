"""`jointdep belief [--watch] [--namespace NS]`: print the published dependency belief as a table.

The belief comes from jointdep/belief/latest (latched, keep-last 1): the latest revision at once,
whenever this command starts. With `--watch`, a table for every new observation count (belief_node
also publishes a new revision for every new segmentation; those between two observations are not
tables of their own), and one line when the explorer's latched progress (jointdep/progress) says it
has done its steps, after the table of a belief that holds all its observations, or when it left
the graph before.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from jointdep_ros.cli.namespace import add_namespace_argument


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """--watch, the namespace of the graph and how long to wait for the first belief."""
    parser.add_argument('--watch', action='store_true',
                        help='print the belief again after every new observation and say when the exploration has '
                             'finished (until Ctrl-C)')
    parser.add_argument('--timeout', type=float, default=10.0,
                        help='seconds to wait for a belief on jointdep/belief/latest (default 10)')
    add_namespace_argument(parser, 'the graph whose belief is shown')


def table_key(msg: Any) -> tuple[str, int, int]:
    """What makes a belief a new table: its exploration, reset epoch and observation count."""
    return str(msg.exploration), int(msg.epoch), int(msg.observations)


def belief_table(msg: Any) -> str:
    """Rows: slave joints; columns: every master candidate then independent; '-' where a joint is itself."""
    from jointdep_ros.conversions import belief_from_msg

    belief = belief_from_msg(msg)
    columns = [j for j in belief] + ['independent']
    width = max([len(c) for c in columns] + [6])
    lines = [f'belief after {msg.observations} observations (entropy sum {msg.entropy_sum:.3f} nat); '
             'row: joint, column: its master',
             ' ' * width + '  ' + '  '.join(f'{c:>{width}}' for c in columns)]
    for joint, posterior in belief.items():
        cells = ['-' if c == joint else f'{posterior.get(c, 0.0):.3f}' for c in columns]
        lines.append(f'{joint:<{width}}  ' + '  '.join(f'{cell:>{width}}' for cell in cells))
    return '\n'.join(lines)


class ExplorationEnd:
    """The explorer's progress as it publishes it (jointdep/progress), and whether it is still in the graph."""

    def __init__(self, node: Any) -> None:
        from jointdep_msgs.msg import ExplorationProgress
        from jointdep_node.names import PROGRESS
        from jointdep_node.qos import state_qos

        self._node = node
        self._progress: Any = None
        self._said: tuple[str, int] | None = None      # the explorer and progress revision the line was said for
        node.create_subscription(ExplorationProgress, PROGRESS, self._on_progress, state_qos())

    def _on_progress(self, msg: Any) -> None:
        self._progress = msg

    def news(self, latest: Any) -> str | None:
        """The closing line of an exploration, once (None before and after); call after every spin."""
        from jointdep_msgs.msg import ExplorationProgress
        from jointdep_node.names import PROGRESS

        progress = self._progress
        if progress is None or self._said == (progress.explorer, progress.revision):
            return None
        if progress.phase == ExplorationProgress.FINISHED:
            if latest.revision < progress.belief_revision:
                return None     # the belief that holds its last observations is on its way
            line = f'exploration finished: {progress.explorer} did all its {progress.steps} steps'
        elif self._node.count_publishers(PROGRESS) == 0:
            line = (f'{progress.explorer} left the graph after step {progress.step} of {progress.steps}: the '
                    'exploration did not finish')
        else:
            return None
        self._said = (progress.explorer, progress.revision)
        return line


def _watch(probe: Any, beliefs: list[Any]) -> None:
    """Print a table per new observation count and the exploration's closing line, until Ctrl-C."""
    end = ExplorationEnd(probe.node)
    shown = beliefs[-1]
    while True:
        probe.spin(0.1)
        latest = beliefs[-1]
        if table_key(latest) != table_key(shown):
            print('\n' + belief_table(latest), flush=True)
            shown = latest
        line = end.news(latest)
        if line is not None:
            if latest.revision != shown.revision:       # a new segmentation after the last observation
                print('\n' + belief_table(latest), flush=True)
                shown = latest
            print(line, flush=True)


def main(args: argparse.Namespace) -> int:
    """0 after printing (or when --watch is stopped with Ctrl-C), 1 when no belief arrived in time."""
    from jointdep_msgs.msg import DependencyBelief
    from jointdep_node.context import PrivateNode
    from jointdep_node.qos import state_qos
    from jointdep_node.names import BELIEF_LATEST

    with PrivateNode('jointdep_belief_cli', namespace=args.namespace or None) as probe:
        beliefs: list[Any] = []         # the latest only

        def keep(msg: Any) -> None:
            beliefs[:] = [msg]

        probe.node.create_subscription(DependencyBelief, BELIEF_LATEST, keep, state_qos())
        try:
            if not probe.spin_until(lambda: bool(beliefs), args.timeout):
                print(f'jointdep belief: nothing on {probe.node.resolve_topic_name(BELIEF_LATEST)} within '
                      f'{args.timeout:g} s (is belief_node running in this namespace (--namespace, '
                      'ROS_NAMESPACE) and on this ROS_DOMAIN_ID?)', file=sys.stderr)
                return 1
            print(belief_table(beliefs[-1]), flush=True)
            if args.watch:
                _watch(probe, beliefs)
            return 0
        except KeyboardInterrupt:
            return 0
