"""`jointdep belief [--watch] [--namespace NS]`: print the published dependency belief as a table.

With `--watch`, a table for every new observation count (belief_node also publishes a new revision
for every new segmentation; those between two observations are not tables of their own) and, once
the explorer that published `jointdep/action` has left the graph (maxce_node ends when its steps are
done), one line saying whether it finished them, after the table of belief_node's last belief.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from jointdep_ros.cli.namespace import add_namespace_argument

# The node name of an endpoint whose participant DDS has not described yet (it is named a moment later).
UNKNOWN_NODE = '_NODE_NAME_UNKNOWN_'


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """--watch, the namespace of the graph and how long to wait for the first belief."""
    parser.add_argument('--watch', action='store_true',
                        help='print the belief again after every new observation and say when the exploration has '
                             'finished (until Ctrl-C)')
    parser.add_argument('--timeout', type=float, default=10.0,
                        help='seconds to wait for a belief on jointdep/belief (default 10)')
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
    """Watches the explorer as ROS shows it: the node publishing jointdep/action, its `max_actions`, its last step.

    When it leaves the graph, belief_node's state is asked for once: its revision is the belief the
    exploration ended with, and `news` gives the closing line once a belief of that revision arrived.
    """

    def __init__(self, node: Any, timeout: float) -> None:
        from jointdep_msgs.msg import ExplorationAction
        from jointdep_msgs.srv import GetBeliefState
        from jointdep_node.qos import state_qos
        from jointdep_node.names import ACTION, BELIEF_STATE

        self._node = node
        self._timeout = timeout
        self._action = node.resolve_topic_name(ACTION)
        self._state = node.create_client(GetBeliefState, BELIEF_STATE)
        self._explorer: str | None = None
        self._steps: int | None = None
        self._last_step = 0
        self._parameters: Any = None         # the explorer's parameter service
        self._asked: list[Any] = []          # requests of max_actions (resent: a first answer can be lost)
        self._asked_at = 0.0
        self._final: list[Any] = []          # requests of belief_node's state after the explorer left
        self._left_at = 0.0
        self._line = ''
        node.create_subscription(ExplorationAction, ACTION, self._on_action, state_qos())

    def _on_action(self, msg: Any) -> None:
        self._last_step = int(msg.step)

    def _ask_steps(self, namespace: str, name: str) -> None:
        from rcl_interfaces.srv import GetParameters

        self._parameters = self._node.create_client(GetParameters, f'{namespace.rstrip("/")}/{name}/get_parameters')
        self._asked, self._asked_at = [], 0.0

    def _poll_steps(self) -> None:
        from rcl_interfaces.srv import GetParameters
        from jointdep_node.handshake import RESEND_PERIOD

        for future in self._asked:
            if future.done() and future.result() is not None and future.result().values:
                self._steps = int(future.result().values[0].integer_value)
                return
        if self._parameters.service_is_ready() and time.monotonic() - self._asked_at > RESEND_PERIOD:
            self._asked.append(self._parameters.call_async(GetParameters.Request(names=['max_actions'])))
            self._asked_at = time.monotonic()

    def news(self, latest: Any) -> str | None:
        """The closing line of an exploration, once (None before and after); call after every spin."""
        publishers = self._node.get_publishers_info_by_topic(self._action)
        named = [p for p in publishers if p.node_name != UNKNOWN_NODE]
        if self._explorer is None and not self._final and named:
            self._explorer = f'{named[0].node_namespace.rstrip("/")}/{named[0].node_name}'
            self._steps = None
            self._ask_steps(named[0].node_namespace, named[0].node_name)
        if self._explorer is None:
            return self._closing(latest)
        if self._steps is None:
            self._poll_steps()
        if not publishers:      # the explorer left the graph: what does belief_node hold now?
            from jointdep_msgs.srv import GetBeliefState

            self._line = (f'exploration finished: {self._explorer} did all its {self._steps} steps and left'
                          if self._steps is not None and self._last_step >= self._steps else
                          f'{self._explorer} left the graph after step {self._last_step}'
                          f'{"" if self._steps is None else f" of {self._steps}"}: the exploration did not finish')
            self._explorer = None
            self._left_at = time.monotonic()
            self._final = [self._state.call_async(GetBeliefState.Request())] if self._state.service_is_ready() else []
            if not self._final:
                return self._take_line()
        return None

    def _closing(self, latest: Any) -> str | None:
        """The closing line once the belief belief_node held when the explorer left has arrived (or time is up)."""
        if not self._final:
            return None
        state = self._final[0].result() if self._final[0].done() else None
        if state is not None and latest.revision >= state.revision or time.monotonic() - self._left_at > self._timeout:
            self._final = []
            return self._take_line()
        return None

    def _take_line(self) -> str:
        line, self._line = self._line, ''
        return line


def _watch(probe: Any, beliefs: list[Any], timeout: float) -> None:
    """Print a table per new observation count and the exploration's closing line, until Ctrl-C."""
    end = ExplorationEnd(probe.node, timeout)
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
    from jointdep_node.names import BELIEF

    with PrivateNode('jointdep_belief_cli', namespace=args.namespace or None) as probe:
        beliefs: list[Any] = []
        probe.node.create_subscription(DependencyBelief, BELIEF, beliefs.append, state_qos())
        try:
            if not probe.spin_until(lambda: bool(beliefs), args.timeout):
                print(f'jointdep belief: nothing on {probe.node.resolve_topic_name(BELIEF)} within {args.timeout:g} s '
                      '(is belief_node running in this namespace (--namespace, ROS_NAMESPACE) and on this '
                      'ROS_DOMAIN_ID?)', file=sys.stderr)
                return 1
            print(belief_table(beliefs[-1]), flush=True)
            if args.watch:
                _watch(probe, beliefs, args.timeout)
            return 0
        except KeyboardInterrupt:
            return 0
