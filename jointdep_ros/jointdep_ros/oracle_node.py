"""The locking-state oracle `/jointdep/oracle/query`: the simulator's ground truth or the person at the terminal."""

from __future__ import annotations

import sys
import threading

from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import JointState

from jointdep_msgs.srv import QueryLockingState
from jointdep_ros.parameters import Spec, declare_all, one_of, positive, topic_name
from jointdep_ros.qos import latest_qos
from jointdep_ros.spinning import InFlight, spin_node
from jointdep_ros.terminal import Terminal, parse_locking_answer

__all__ = ['PARAMETERS', 'OracleNode', 'main']

SERVICE = '/jointdep/oracle/query'


# Every parameter of the node, with its default and check (config/*.yaml and the launch file use these).
PARAMETERS: dict[str, Spec] = {
        'backend': Spec('sim', 'sim: forward to the simulator; human: ask the person at this terminal',
                        one_of('sim', 'human'), read_only=True),
        'sim_service': Spec('/fake_pr2/locking_state', 'ground-truth service of the simulator',
                            topic_name, read_only=True),
        'timeout': Spec(5.0, 'seconds to wait for the simulator (service discovery and answer)', positive),
        'joint_states_topic': Spec('/joint_states', 'configuration shown to the person (human backend)',
                                   topic_name, read_only=True),
}

class OracleNode(Node):
    """Serves QueryLockingState with backend `sim` (forwarded, with a timeout) or `human` (asked at stdin)."""

    def __init__(self) -> None:
        super().__init__('oracle_node')
        params = declare_all(self, PARAMETERS)
        self.backend: str = params['backend']
        group = ReentrantCallbackGroup()
        self._state_lock = threading.Lock()
        self._names: list[str] = []
        self._positions: list[float] = []
        self._terminal: Terminal | None = None
        self._in_flight = InFlight()
        if self.backend == 'sim':
            self._client = self.create_client(QueryLockingState, params['sim_service'], callback_group=group)
        else:
            self._terminal = Terminal(sys.stdin, sys.stdout)
            self.create_subscription(JointState, params['joint_states_topic'], self._on_joint_state,
                                     latest_qos(), callback_group=group)
        self.create_service(QueryLockingState, SERVICE, self._on_query, callback_group=group)
        self.get_logger().info(f'serving {SERVICE} with backend {self.backend}')

    def _on_joint_state(self, msg: JointState) -> None:
        if len(msg.name) != len(msg.position):
            return
        with self._state_lock:
            self._names, self._positions = list(msg.name), [float(p) for p in msg.position]

    def _on_query(self, request: QueryLockingState.Request,
                  response: QueryLockingState.Response) -> QueryLockingState.Response:
        with self._in_flight.track():
            answer = self._ask_sim(request) if self.backend == 'sim' else self._ask_human(request.joint)
        if answer.success:
            self.get_logger().info(f'{request.joint}: {"locked" if answer.locked else "unlocked"}')
        else:
            self.get_logger().warning(f'{request.joint}: no answer ({answer.message})')
        return answer

    def _ask_sim(self, request: QueryLockingState.Request) -> QueryLockingState.Response:
        timeout = float(self.get_parameter('timeout').value)
        if not self._client.wait_for_service(timeout_sec=timeout):
            return QueryLockingState.Response(
                success=False, message=f'{self._client.srv_name} not available after {timeout:g} s')
        future = self._client.call_async(QueryLockingState.Request(joint=request.joint))
        done = threading.Event()
        future.add_done_callback(lambda _: done.set())
        if not done.wait(timeout):
            self._client.remove_pending_request(future)
            return QueryLockingState.Response(
                success=False, message=f'{self._client.srv_name} did not answer within {timeout:g} s')
        result = future.result()
        if result is None:
            return QueryLockingState.Response(success=False, message=f'{self._client.srv_name} call failed')
        return result

    def _ask_human(self, joint: str) -> QueryLockingState.Response:
        if self._terminal is None:
            return QueryLockingState.Response(success=False, message='no terminal')
        with self._state_lock:
            names, positions = list(self._names), list(self._positions)
        shown = ', '.join(f'{n}={p:.4f}' for n, p in zip(names, positions)) or 'unknown (no joint states yet)'
        locked = self._terminal.ask(
            f"oracle: is joint '{joint}' locked? configuration: {shown}\n"
            "answer locked (l) or unlocked (u):",
            parse_locking_answer, "please answer exactly 'locked', 'l', 'unlocked' or 'u':")
        if locked is None:
            reason = 'the terminal was closed (EOF)' if self._terminal.ended else 'interrupted at the terminal'
            return QueryLockingState.Response(success=False, message=reason)
        with self._state_lock:
            names, positions = list(self._names), list(self._positions)
        return QueryLockingState.Response(success=True, locked=locked, names=names, positions=positions)

    def interrupt(self, timeout: float = 2.0) -> None:
        """Answer a pending human question with a failure (Ctrl-C) and wait until it has been sent."""
        if self._terminal is not None:
            self._terminal.interrupt()
        self._in_flight.wait_idle(timeout)


def main(args: list[str] | None = None) -> int:
    """Run the oracle node until Ctrl-C; a pending human question is answered `success: false`."""
    return spin_node('oracle_node', OracleNode, args, threads=4,
                     on_interrupt=lambda node: node.interrupt() if isinstance(node, OracleNode) else None)
