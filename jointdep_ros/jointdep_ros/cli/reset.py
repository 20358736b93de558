"""`jointdep reset`: start the exploration of a running graph over (what `ros2 service call .../reset` does).

belief_node archives its observation log and publishes the prior again; a running maxce_node
goes on from that belief. The reset counts as done when belief_node answers, or when it publishes
a belief of a later epoch (a fresh client's first answer can be lost on the way back).
"""

from __future__ import annotations

import argparse
import sys

from jointdep_ros.cli.namespace import add_namespace_argument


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
    from jointdep_ros.belief_node import BELIEF, RESET

    with PrivateNode('jointdep_reset', namespace=args.namespace or None) as probe:
        beliefs: list[DependencyBelief] = []
        probe.node.create_subscription(DependencyBelief, BELIEF, beliefs.append, state_qos())
        client = probe.node.create_client(Trigger, RESET)
        service = probe.node.resolve_service_name(RESET)
        topic = probe.node.resolve_topic_name(BELIEF)
        if not client.wait_for_service(timeout_sec=args.timeout):
            print(f'jointdep reset: {service} not available after {args.timeout:g} s (is the graph in another '
                  'namespace? --namespace or ROS_NAMESPACE; another ROS_DOMAIN_ID?)', file=sys.stderr)
            return 1
        if not probe.spin_until(lambda: bool(beliefs), args.timeout):
            print(f'jointdep reset: no belief on {topic} within {args.timeout:g} s', file=sys.stderr)
            return 1
        before = beliefs[-1]
        future = client.call_async(Trigger.Request())
        probe.spin_until(lambda: future.done() or beliefs[-1].epoch > before.epoch, args.timeout)
        if future.done() and future.result() is not None:
            answer = future.result()
            if not answer.success:
                print(f'jointdep reset: {service} refused: {answer.message}', file=sys.stderr)
                return 1
            print(f'reset {service}: {before.observations} observations cleared; {answer.message}')
            return 0
        if beliefs[-1].epoch > before.epoch:
            print(f'reset {service}: {before.observations} observations cleared; the belief on {topic} is at epoch '
                  f'{beliefs[-1].epoch} (the answer itself did not arrive)')
            return 0
        print(f'jointdep reset: {service} gave no answer within {args.timeout:g} s', file=sys.stderr)
        return 1
