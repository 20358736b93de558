"""`jointdep oracle query JOINT` asks the locking-state oracle; `jointdep oracle serve` runs it in the foreground."""

from __future__ import annotations

import argparse
import sys

from jointdep_node.processes import ros_arguments
from jointdep_ros.cli import run
from jointdep_ros.cli.namespace import add_namespace_argument


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Subcommands `query` and `serve`."""
    sub = parser.add_subparsers(dest='command', required=True)
    query = sub.add_parser('query', help='ask jointdep/oracle/query whether JOINT is locked')
    query.add_argument('joint')
    query.add_argument('--timeout', type=float, default=10.0,
                       help='seconds to wait for the service and for the answer (default 10)')
    add_namespace_argument(query, 'the oracle')
    serve = sub.add_parser('serve', help='run oracle_node in the foreground')
    serve.add_argument('--backend', choices=('sim', 'human', 'probe'), default='sim',
                       help='sim: the simulator\'s ground truth; human: ask at this terminal; probe: by touch '
                            '(MoveJoints and joint states; needs --world)')
    serve.add_argument('--world', default='', help='world name or file (required by the probe backend)')
    serve.add_argument('--ros-args', dest='ros_args', nargs=argparse.REMAINDER, default=[],
                       help='the rest are ROS arguments for the node (-r __ns:=/cabinet1, -p name:=value)')


def query(joint: str, timeout: float, namespace: str = '') -> tuple[bool, str]:
    """(answered, line to print): `drawer: locked`, or the reason there is no answer."""
    from jointdep_msgs.srv import QueryLockingState
    from jointdep_node.context import PrivateNode
    from jointdep_node.handshake import Handshake
    from jointdep_node.names import ORACLE

    with PrivateNode('jointdep_oracle_query', namespace=namespace or None) as probe:
        client = probe.node.create_client(QueryLockingState, ORACLE)
        name = probe.node.resolve_service_name(ORACLE)
        if not client.wait_for_service(timeout_sec=timeout):
            return False, f'{joint}: no answer: {name} not available after {timeout:g} s'
        # a person or a probing push answers the real question: it is asked once, after a refused one is answered
        if not probe.spin_until(Handshake.for_requests(client).answered, timeout):
            return False, f'{joint}: no answer: {name} answered no request within {timeout:g} s'
        future = client.call_async(QueryLockingState.Request(joint=joint))
        if not probe.spin_until(future.done, timeout) or future.result() is None:
            return False, f'{joint}: no answer within {timeout:g} s'
        answer = future.result()
        if not answer.success:
            return False, f'{joint}: no answer: {answer.message}'
        sure = f' (p_wrong {answer.p_wrong:.3g})' if answer.p_wrong > 0.0 else ''
        return True, f'{joint}: {"locked" if answer.locked else "unlocked"}{sure}'


def main(args: argparse.Namespace) -> int:
    """0 when the oracle answered (or the server ran and stopped cleanly), 1 otherwise."""
    if args.command == 'query':
        answered, line = query(args.joint, args.timeout, args.namespace)
        print(line, file=sys.stdout if answered else sys.stderr)
        return 0 if answered else 1
    extra = ['--ros-args', *args.ros_args]
    parameters = {'backend': args.backend} | ({'world': args.world} if args.world else {})
    return run.main(argparse.Namespace(package='jointdep_ros', executable='oracle_node',
                                       argv=[*extra, *ros_arguments(parameters)]))
