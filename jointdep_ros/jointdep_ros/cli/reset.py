"""`jointdep reset`: start the exploration of a running graph over (what `ros2 service call .../reset` does).

belief_node archives its observation log and publishes the prior again; a running maxce_node
goes on from that belief. What belief_node held before comes from its latest belief (latched on
jointdep/belief/latest). The reset counts as done when belief_node answers, or when it publishes a
belief of a later epoch than that one (a fresh client's first answer can be lost on the way back).
"""

from __future__ import annotations

import argparse
import sys

from jointdep_ros.cli.namespace import add_namespace_argument

ANSWER_AFTER_BELIEF = 2.0    # [s] to wait for the answer once the belief of the new epoch arrived


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The graph's namespace and how long to wait for its belief_node."""
    add_namespace_argument(parser, 'the graph whose belief_node is reset')
    parser.add_argument('--timeout', type=float, default=10.0,
                        help='seconds to wait for belief_node and for its answer (default 10)')


def main(args: argparse.Namespace) -> int:
    """0 when belief_node reset its log, 1 when it refused or did not answer, 2 for a bad argument."""
    if not args.timeout > 0:
        print(f'jointdep reset: --timeout must be > 0 s, got {args.timeout:g}', file=sys.stderr)
        return 2
    from std_srvs.srv import Trigger

    from jointdep_msgs.msg import DependencyBelief
    from jointdep_node.context import PrivateNode
    from jointdep_node.qos import state_qos
    from jointdep_node.names import BELIEF_LATEST, RESET

    with PrivateNode('jointdep_reset', namespace=args.namespace or None) as probe:
        beliefs: list[DependencyBelief] = []
        probe.node.create_subscription(DependencyBelief, BELIEF_LATEST, beliefs.append, state_qos())
        client = probe.node.create_client(Trigger, RESET)
        service = probe.node.resolve_service_name(RESET)
        if not client.wait_for_service(timeout_sec=args.timeout):
            print(f'jointdep reset: {service} not available after {args.timeout:g} s (is the graph in another '
                  'namespace? --namespace or ROS_NAMESPACE; another ROS_DOMAIN_ID?)', file=sys.stderr)
            return 1
        if not probe.spin_until(lambda: bool(beliefs), args.timeout):
            print(f'jointdep reset: no belief on {probe.node.resolve_topic_name(BELIEF_LATEST)} within '
                  f'{args.timeout:g} s', file=sys.stderr)
            return 1
        before = beliefs[-1]
        future = client.call_async(Trigger.Request())

        def reset_seen() -> bool:
            return any(b.epoch > before.epoch for b in beliefs)

        probe.spin_until(lambda: future.done() or reset_seen(), args.timeout)
        if reset_seen():            # belief_node publishes the new belief just before it answers
            probe.spin_until(future.done, ANSWER_AFTER_BELIEF)
        held = before.observations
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
            print(f'reset {service}: {cleared}; the belief on {probe.node.resolve_topic_name(BELIEF_LATEST)} is at '
                  f'epoch {epoch} (the answer itself did not arrive)')
            return 0
        print(f'jointdep reset: {service} gave no answer within {args.timeout:g} s', file=sys.stderr)
        return 1
