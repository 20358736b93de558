"""`jointdep reset`: start the exploration of a running graph over (what `ros2 service call .../reset` does).

belief_node archives its observation log and publishes the prior again; a running maxce_node
goes on from that belief. The reset counts as done when belief_node answers, or when it publishes
a belief of a later epoch than its state before the call showed (a fresh client's first answer
can be lost on the way back).
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from jointdep_ros.cli.namespace import add_namespace_argument

ANSWER_AFTER_BELIEF = 2.0    # [s] to wait for the answer once the belief of the new epoch arrived


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The graph's namespace and how long to wait for its belief_node."""
    add_namespace_argument(parser, 'the graph whose belief_node is reset')
    parser.add_argument('--timeout', type=float, default=10.0,
                        help='seconds to wait for belief_node and for its answer (default 10)')


def _held(probe: Any, client: Any, timeout: float) -> Any:
    """belief_node's state before the reset (asked again every RESEND_PERIOD s: a read-only request may be
    repeated, and a fresh client's first answer can be lost); None if none came within `timeout`."""
    from jointdep_msgs.srv import GetBeliefState
    from jointdep_node.handshake import RESEND_PERIOD

    end = time.monotonic() + timeout
    while time.monotonic() < end:
        future = client.call_async(GetBeliefState.Request())
        if probe.spin_until(future.done, min(RESEND_PERIOD, max(0.0, end - time.monotonic()))):
            return future.result()
    return None


def main(args: argparse.Namespace) -> int:
    """0 when belief_node reset its log, 1 when it refused or did not answer, 2 for a bad argument."""
    if not args.timeout > 0:
        print(f'jointdep reset: --timeout must be > 0 s, got {args.timeout:g}', file=sys.stderr)
        return 2
    from std_srvs.srv import Trigger

    from jointdep_msgs.msg import DependencyBelief
    from jointdep_msgs.srv import GetBeliefState
    from jointdep_node.context import PrivateNode
    from jointdep_node.qos import BELIEF_HISTORY, state_qos
    from jointdep_node.names import BELIEF, BELIEF_STATE, RESET

    with PrivateNode('jointdep_reset', namespace=args.namespace or None) as probe:
        beliefs: list[DependencyBelief] = []
        probe.node.create_subscription(DependencyBelief, BELIEF, beliefs.append, state_qos(BELIEF_HISTORY))
        client = probe.node.create_client(Trigger, RESET)
        state = probe.node.create_client(GetBeliefState, BELIEF_STATE)
        service = probe.node.resolve_service_name(RESET)
        if not client.wait_for_service(timeout_sec=args.timeout) or not state.wait_for_service(timeout_sec=1.0):
            print(f'jointdep reset: {service} not available after {args.timeout:g} s (is the graph in another '
                  'namespace? --namespace or ROS_NAMESPACE; another ROS_DOMAIN_ID?)', file=sys.stderr)
            return 1
        before = _held(probe, state, args.timeout)
        if before is None:
            print(f'jointdep reset: {probe.node.resolve_service_name(BELIEF_STATE)} gave no answer within '
                  f'{args.timeout:g} s', file=sys.stderr)
            return 1
        future = client.call_async(Trigger.Request())

        def reset_seen() -> bool:
            return any(b.epoch > before.epoch for b in beliefs)

        probe.spin_until(lambda: future.done() or reset_seen(), args.timeout)
        if reset_seen():            # belief_node publishes the new belief just before it answers
            probe.spin_until(future.done, ANSWER_AFTER_BELIEF)
        held = len(before.observations)
        cleared = f'{held} observation{"" if held == 1 else "s"} cleared'
        if future.done() and future.result() is not None:
            answer = future.result()
            if not answer.success:
                print(f'jointdep reset: {service} refused: {answer.message}', file=sys.stderr)
                return 1
            print(f'reset {service}: {cleared}; {answer.message}')
            return 0
        if reset_seen():
            epoch = max(b.epoch for b in beliefs)
            print(f'reset {service}: {cleared}; the belief on {probe.node.resolve_topic_name(BELIEF)} is at epoch '
                  f'{epoch} (the answer itself did not arrive)')
            return 0
        print(f'jointdep reset: {service} gave no answer within {args.timeout:g} s', file=sys.stderr)
        return 1
