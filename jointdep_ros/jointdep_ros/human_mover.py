"""MoveJoints served by a person: says which joint to move where, waits for confirmation, reads /joint_states."""

from __future__ import annotations

import math
import sys
import threading

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.action.server import ServerGoalHandle
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import JointState

from jointdep_msgs.action import MoveJoints
from jointdep_ros.parameters import Spec, declare_all, positive, topic_name
from jointdep_ros.qos import latest_qos
from jointdep_ros.spinning import InFlight, spin_node
from jointdep_ros.terminal import Terminal

__all__ = ['PARAMETERS', 'HumanMover', 'main', 'parse_confirmation']

_CONFIRM = {'': 'done', 'd': 'done', 'done': 'done', 'f': 'failed', 'fail': 'failed', 'failed': 'failed'}


def parse_confirmation(line: str) -> str | None:
    """'done' for Enter/d/done, 'failed' for f/fail/failed (any case), None for anything else."""
    return _CONFIRM.get(line.strip().lower())


# Every parameter of the node, with its default and check (config/*.yaml and the launch file use these).
PARAMETERS: dict[str, Spec] = {
        'action_name': Spec('/human_mover/move_joints', 'MoveJoints action served', topic_name,
                            read_only=True),
        'joint_states_topic': Spec('/joint_states', 'where the reached configuration is read',
                                   topic_name, read_only=True),
        'tolerance': Spec(0.02, 'a joint counts as reached within this distance [rad or m]', positive),
        'feedback_period': Spec(0.5, 'seconds between feedback messages while waiting', positive,
                                read_only=True),
}

class HumanMover(Node):
    """Action server for robots without a furniture controller: the person moves the joint."""

    def __init__(self) -> None:
        super().__init__('human_mover')
        params = declare_all(self, PARAMETERS)
        group = ReentrantCallbackGroup()
        self._lock = threading.Lock()
        self._state: dict[str, float] = {}
        self._active: tuple[ServerGoalHandle, list[str]] | None = None
        self._terminal = Terminal(sys.stdin, sys.stdout)
        self._in_flight = InFlight()
        self.create_subscription(JointState, params['joint_states_topic'], self._on_joint_state,
                                 latest_qos(), callback_group=group)
        self._server = ActionServer(self, MoveJoints, params['action_name'], self._execute,
                                    goal_callback=self._on_goal, cancel_callback=self._on_cancel,
                                    callback_group=group)
        self.create_timer(params['feedback_period'], self._send_feedback, callback_group=group)
        self.get_logger().info(f"serving {params['action_name']}; the person at this terminal moves the joints")

    def _on_joint_state(self, msg: JointState) -> None:
        if len(msg.name) != len(msg.position):
            return
        with self._lock:
            self._state.update({n: float(p) for n, p in zip(msg.name, msg.position) if math.isfinite(p)})

    def _on_goal(self, goal: MoveJoints.Goal) -> GoalResponse:
        if len(goal.names) != len(goal.positions) or not goal.names:
            self.get_logger().warning('goal rejected: names and positions differ in length or are empty')
            return GoalResponse.REJECT
        if not all(math.isfinite(p) for p in goal.positions):
            self.get_logger().warning('goal rejected: non-finite target position')
            return GoalResponse.REJECT
        with self._lock:
            if self._active is not None:
                self.get_logger().warning('goal rejected: another motion is being done by the person')
                return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _on_cancel(self, _goal: ServerGoalHandle) -> CancelResponse:
        self._terminal.interrupt()
        return CancelResponse.ACCEPT

    def _current(self, names: list[str]) -> list[float]:
        with self._lock:
            return [self._state.get(n, math.nan) for n in names]

    def _send_feedback(self) -> None:
        with self._lock:
            active = self._active
        if active is not None:
            active[0].publish_feedback(MoveJoints.Feedback(current=self._current(active[1])))

    def _execute(self, handle: ServerGoalHandle) -> MoveJoints.Result:
        with self._in_flight.track():
            return self._move(handle)

    def _move(self, handle: ServerGoalHandle) -> MoveJoints.Result:
        goal: MoveJoints.Goal = handle.request
        names = list(goal.names)
        with self._lock:
            self._active = (handle, names)
        try:
            now = self._current(names)
            lines = [f"  move '{n}' to {t:.4f} (now {c:.4f})" for n, t, c in zip(names, goal.positions, now)]
            answer = self._terminal.ask(
                'human_mover: please move the furniture:\n' + '\n'.join(lines)
                + "\npress Enter when done, or type 'fail' if it does not move:",
                parse_confirmation, "please press Enter (done) or type 'fail':")
        finally:
            with self._lock:
                self._active = None
        achieved = self._current(names)
        if answer is None:
            reason = 'the terminal was closed (EOF)' if self._terminal.ended else 'interrupted'
            if handle.is_cancel_requested:
                handle.canceled()
            else:
                handle.abort()
            return MoveJoints.Result(reached=False, achieved=achieved, message=f'no confirmation: {reason}')
        tolerance = float(self.get_parameter('tolerance').value)
        missing = [n for n, a in zip(names, achieved) if math.isnan(a)]
        off = [n for n, a, t in zip(names, achieved, goal.positions) if abs(a - t) > tolerance]
        reached = not missing and not off
        message = ('' if reached else
                   f'no joint state for {", ".join(missing)}' if missing else
                   f'{", ".join(off)} not within {tolerance:g} of the target'
                   + (' (the person reported it does not move)' if answer == 'failed' else ''))
        handle.succeed()
        self.get_logger().info(f'motion {"reached" if reached else "not reached"}: {message or "ok"}')
        return MoveJoints.Result(reached=reached, achieved=achieved, message=message)

    def interrupt(self, timeout: float = 2.0) -> None:
        """Give up a pending confirmation (Ctrl-C) and let its result be sent."""
        self._terminal.interrupt()
        self._in_flight.wait_idle(timeout)


def main(args: list[str] | None = None) -> int:
    """Run the human mover until Ctrl-C."""
    return spin_node('human_mover', HumanMover, args, threads=4,
                     on_interrupt=lambda node: node.interrupt() if isinstance(node, HumanMover) else None)
