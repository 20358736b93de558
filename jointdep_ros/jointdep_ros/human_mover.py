"""MoveJoints served by a person: says which joint to move where, waits for confirmation, reads joint_states.

Names are relative (`human_mover/move_joints`, `joint_states`), so a namespace moves the node.
Joint states are checked with jointdep_ros.validation, goals with jointdep_node.moves (rejected at
the goal response, the reason on the action's refusals topic); a goal for a joint whose position
the node has not seen yet is rejected too, since the person could not be told where it is now. Once
the input has ended (a pipe of confirmations used up, Ctrl-D), the goal aborts, the node says so
once and stops with exit status 1: nobody is left to move the furniture.
"""

from __future__ import annotations

import math
import sys

from rclpy.action import CancelResponse
from rclpy.action.server import ServerGoalHandle
from rclpy.node import Node
from sensor_msgs.msg import JointState

from jointdep_core.explorer import MotionOutcome
from jointdep_core.world import load_world
from jointdep_msgs.action import MoveJoints
from jointdep_node.moves import GoalRules, MoveServer, Refusal, finish, refusal
from jointdep_node.names import HUMAN_MOVE, JOINT_STATES
from jointdep_node.parameters import Spec, at_least, declare_all, positive, topic_name
from jointdep_node.qos import latest_qos
from jointdep_node.readiness import Readiness
from jointdep_node.rejections import WARN_PERIOD, Rejections
from jointdep_node.spinning import spin_node
from jointdep_node.waits import Waits
from jointdep_ros.terminal import END_OF_INPUT, Terminal, stop_at_end_of_input
from jointdep_ros.validation import JointRules, Rejection, validate_joint_state

__all__ = ['PARAMETERS', 'HumanMover', 'main', 'parse_confirmation']

_CONFIRM = {'': 'done', 'd': 'done', 'done': 'done', 'f': 'failed', 'fail': 'failed', 'failed': 'failed'}


def parse_confirmation(line: str) -> str | None:
    """'done' for Enter/d/done, 'failed' for f/fail/failed (any case), None for anything else."""
    return _CONFIRM.get(line.strip().lower())


# Every parameter of the node, with its default and check (config/*.yaml and the launch file use these).
PARAMETERS: dict[str, Spec] = {
        'action_name': Spec(HUMAN_MOVE, 'MoveJoints action served (relative name)', topic_name,
                            read_only=True),
        'joint_states_topic': Spec(JOINT_STATES, 'where the reached configuration is read (relative name)',
                                   topic_name, read_only=True),
        'tolerance': Spec(0.02, 'a joint counts as reached within this distance [rad or m]', positive),
        'feedback_period': Spec(0.5, 'seconds between feedback messages while waiting', positive,
                                read_only=True),
        'world': Spec('', "world name or file: goals and joint states are checked against its joints and limits "
                          "('' = any joint the joint states name)", read_only=True),
        'limit_tolerance': Spec(0.05, 'a joint state this far outside the limits [rad or m] is clipped, '
                                      'farther is rejected', at_least(0.0), read_only=True),
        'warn_period': WARN_PERIOD,
}

class HumanMover(Node):
    """Action server for robots without a furniture controller: the person moves the joint."""

    def __init__(self) -> None:
        super().__init__('human_mover')
        params = declare_all(self, PARAMETERS)
        world = load_world(params['world']) if params['world'] else None
        tolerance = float(params['limit_tolerance'])
        self._rules = (JointRules.from_world(world, tolerance=tolerance) if world is not None
                       else JointRules(tolerance=tolerance))
        self._goal_rules = GoalRules.of_world(world) if world is not None else GoalRules(None)
        self.rejections = Rejections.of(self)
        self._states_topic = self.resolve_topic_name(params['joint_states_topic'])
        self._state: dict[str, float] = {}
        self._active: tuple[ServerGoalHandle, list[str]] | None = None
        self._accepted = False     # a goal was accepted: others are refused busy until it has ended
        self._waits = Waits(self)
        self._terminal = Terminal(sys.stdin, sys.stdout, self._waits)
        self._readiness = Readiness(self, states=f'joint states on {self._states_topic}')
        self.create_subscription(JointState, params['joint_states_topic'], self._on_joint_state,
                                 latest_qos())
        self._server = MoveServer(self, params['action_name'], self._execute, self._decide,
                                  cancel_callback=self._on_cancel)
        self.create_timer(params['feedback_period'], self._send_feedback)
        self.get_logger().info(
            f"serving {self.resolve_topic_name(params['action_name'])} with joint states from "
            f"{self.resolve_topic_name(params['joint_states_topic'])}; the person at this terminal moves the joints")

    def _on_joint_state(self, msg: JointState) -> None:
        sample = validate_joint_state(msg, self._rules)
        if isinstance(sample, Rejection):
            self.rejections.reject(self._states_topic, sample)
            return
        self._state.update(sample.as_dict())
        self._readiness.met('states')

    def _decide(self, goal: MoveJoints.Goal) -> Refusal | None:
        """Why a goal cannot be given to the person (jointdep_node.moves.refusal), or None: then it is accepted."""
        # the person must be told where the joints are now
        refused = refusal(goal, self._goal_rules, busy=self._accepted, heard=self._state)
        if refused is None:
            self._accepted = True
        return refused

    def _on_cancel(self, _goal: ServerGoalHandle) -> CancelResponse:
        self._terminal.interrupt()
        return CancelResponse.ACCEPT

    def _current(self, names: list[str]) -> list[float]:
        return [self._state.get(n, math.nan) for n in names]

    def _send_feedback(self) -> None:
        active = self._active
        if active is not None:
            active[0].publish_feedback(MoveJoints.Feedback(current=self._current(active[1])))

    async def _execute(self, handle: ServerGoalHandle) -> MoveJoints.Result:
        goal: MoveJoints.Goal = handle.request
        names = list(goal.names)
        self._active = (handle, names)
        try:
            now = self._current(names)
            lines = [f"  move '{n}' to {t:.4f} (now {c:.4f})" for n, t, c in zip(names, goal.positions, now)]
            answer = await self._terminal.ask(
                'human_mover: please move the furniture:\n' + '\n'.join(lines)
                + "\npress Enter when done, or type 'fail' if it does not move:",
                parse_confirmation, "please press Enter (done) or type 'fail':")
        finally:
            self._active = None
            self._accepted = False
        achieved = self._current(names)
        if answer is None:
            reason = END_OF_INPUT if self._terminal.ended else 'interrupted'
            stop_at_end_of_input(self, self._terminal, 'motions can be confirmed')
            outcome = MotionOutcome.CANCELLED if handle.is_cancel_requested else MotionOutcome.TIMED_OUT
            return finish(handle, outcome, achieved, f'no confirmation: {reason}')
        tolerance = float(self.get_parameter('tolerance').value)
        missing = [n for n, a in zip(names, achieved) if math.isnan(a)]
        off = [n for n, a, t in zip(names, achieved, goal.positions) if abs(a - t) > tolerance]
        reached = not missing and not off
        message = ('' if reached else
                   f'no joint state for {", ".join(missing)}' if missing else
                   f'{", ".join(off)} not within {tolerance:g} of the target'
                   + (' (the person reported it does not move)' if answer == 'failed' else ''))
        self.get_logger().info(f'motion {"reached" if reached else "not reached"}: {message or "ok"}')
        # only the person's word that the joint does not move is evidence of a lock (like a blocked controller);
        # a confirmed motion that ended off target is a motion that did not finish as commanded
        outcome = (MotionOutcome.REACHED if reached else
                   MotionOutcome.BLOCKED if answer == 'failed' else MotionOutcome.TIMED_OUT)
        return finish(handle, outcome, achieved, message)

    async def stop(self) -> bool:
        """A stop signal: give up a pending confirmation; whether one was pending (its result is sent once this
        returns)."""
        pending = self._accepted
        self._terminal.interrupt()
        await self._waits.until(lambda: not self._accepted)
        return pending


def main(args: list[str] | None = None) -> int:
    """Run the human mover until Ctrl-C."""
    return spin_node('human_mover', HumanMover, args, on_stop=HumanMover.stop)
