"""`jointdep belief [--watch]`: print the published dependency belief as a table (once, or on every change)."""

from __future__ import annotations

import argparse
import sys
from typing import Any


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """--watch and how long to wait for the first belief."""
    parser.add_argument('--watch', action='store_true', help='print the belief again after every change')
    parser.add_argument('--timeout', type=float, default=10.0,
                        help='seconds to wait for a belief on /jointdep/belief (default 10)')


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


def main(args: argparse.Namespace) -> int:
    """0 after printing (or when --watch is stopped with Ctrl-C), 1 when no belief arrived in time."""
    from jointdep_msgs.msg import DependencyBelief
    from jointdep_node.context import PrivateNode
    from jointdep_node.qos import state_qos
    from jointdep_ros.belief_node import BELIEF

    with PrivateNode('jointdep_belief_cli') as probe:
        received: list[Any] = []
        probe.node.create_subscription(DependencyBelief, BELIEF, received.append, state_qos())
        try:
            if not probe.spin_until(lambda: bool(received), args.timeout):
                print(f'jointdep belief: nothing on {BELIEF} within {args.timeout:g} s (is belief_node running on '
                      'this ROS_DOMAIN_ID?)', file=sys.stderr)
                return 1
            print(belief_table(received[-1]), flush=True)
            shown = len(received)
            while args.watch:
                probe.spin(0.1)
                if len(received) > shown:
                    shown = len(received)
                    print('\n' + belief_table(received[-1]), flush=True)
            return 0
        except KeyboardInterrupt:
            return 0
