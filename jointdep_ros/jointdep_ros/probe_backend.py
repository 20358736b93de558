"""oracle_node's backend `probe`: the core probe (jointdep_core.probe) carried out with MoveJoints and /joint_states.

Only what a robot has: the MoveJoints action (the push and the way back), the joint states (position,
velocity and effort: the wrist wrench projected on the joint by the robot side, as cpd_node's
`force_mode: effort` reads it) and the ROS clock (simulated time with `use_sim_time`). No ground truth.

A probe is the coroutine of the oracle's probe service, in a mutually exclusive callback group of
its own (rclpy holds the group until the coroutine returns): a robot has one arm, so probes run one
at a time and later requests wait in the executor. It awaits (jointdep_node.waits) what the other
callbacks of the one executor thread fill in (goal response, result, joint states). Times are the
joint states' stamps (the robot's, simulated with fake_pr2); the steady clock only bounds the waits.
The guard cancels the push the moment the force along the joint reaches the limit while the joint
has not given. After a motion's result the probe waits until it has seen the joint states up to that
moment (a subscriber may lag behind a fast simulation). A rejected goal's reason and an accepted
one's outcome are read with jointdep_node.moves.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from rclpy.action import ActionClient
from rclpy.callback_groups import CallbackGroup
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future

from jointdep_core.explorer import MotionOutcome
from jointdep_core.probe import (Felt, ProbeDecision, ProbeFailure, ProbeFailureKind, ProbePlan, ProbeSettings, Push,
                                 Return, Settle, Settled, Stillness, plan_probe, probe_program)
from jointdep_core.world_types import World
from jointdep_msgs.action import MoveJoints
from jointdep_node.handshake import Handshake
from jointdep_node.moves import Refusal, Refusals, ended
from jointdep_node.waits import Waits
from jointdep_ros.validation import JointStateSample

__all__ = ['ProbeBackend', 'probe_qos']

# [s] of wall time after which a motion whose robot clock has not run out is given up (a stopped simulator);
# generous, since a loaded machine runs the simulation slower than real time
STALLED_ROBOT = 60.0


def probe_qos() -> QoSProfile:
    """Fresh joint states rather than every one: a reader that falls behind (a loaded machine, 10 x real time)
    skips old samples instead of lagging seconds behind the robot; a push's peak and travel last many samples."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)


@dataclass
class _Watch:
    """The joint states of one motion or settle wait, filled by the joint-state callback."""

    index: str
    guard: ProbePlan | None = None
    stillness: Stillness | None = None
    t: list[float] = field(default_factory=list)
    position: list[float] = field(default_factory=list)
    effort: list[float] = field(default_factory=list)
    stamp: float = -math.inf
    tripped: bool = False
    settled: tuple[float, float] | None = None


class ProbeBackend:
    """Answers "is joint j locked now" by touch, for `node` (an oracle_node) in `world`."""

    def __init__(self, node: Node, world: World, settings: ProbeSettings, *, move_action: str, timeout: float,
                 group: CallbackGroup, stopping: Callable[[], bool], waits: Waits) -> None:
        self.node = node
        self.world = world
        self.settings = settings
        self.timeout = timeout
        self._stopping = stopping
        self._waits = waits
        self._client = ActionClient(node, MoveJoints, move_action, callback_group=group)
        self._handshake = Handshake.for_goals(self._client)     # before the first probing push
        self._refusals = Refusals(node, move_action, callback_group=group)
        self.move_name = node.resolve_topic_name(move_action)
        self._latest: JointStateSample | None = None
        self._watch: _Watch | None = None

    # --- joint states ----------------------------------------------------------------------------
    def on_joint_state(self, sample: JointStateSample) -> None:
        """Every validated joint state: the latest configuration, and the samples of a motion being watched."""
        self._latest = sample
        watch = self._watch
        if watch is None or watch.index not in sample.names:
            return
        k = sample.names.index(watch.index)
        position = float(sample.positions[k])
        effort = float(sample.efforts[k]) if sample.efforts is not None else math.nan
        velocity = float(sample.velocities[k]) if sample.velocities is not None else math.nan
        watch.t.append(sample.stamp)
        watch.position.append(position)
        watch.effort.append(effort)
        watch.stamp = sample.stamp
        if watch.guard is not None and math.isfinite(effort) and watch.guard.trips(position, effort):
            watch.tripped = True
        if watch.stillness is not None and watch.settled is None and watch.stillness.add(sample.stamp, velocity):
            watch.settled = (position, sample.stamp)
        self._waits.check()

    def configuration(self) -> tuple[list[str], list[float]]:
        """The latest joint state's joints (world order) and positions."""
        latest = self._latest
        if latest is None:
            return [], []
        state = latest.as_dict()
        names = [n for n in self.world.names if n in state]
        return names, [state[n] for n in names]

    def _stamp(self) -> float:
        """The latest joint state's stamp [s] (-inf before the first)."""
        return self._latest.stamp if self._latest is not None else -math.inf

    def _now(self) -> float:
        """The robot's time [s]: ROS time (its /clock with use_sim_time), never behind the latest joint state's
        stamp: before the first /clock message ROS time is 0, and a push timed from 0 would time out at once."""
        return max(self.node.get_clock().now().nanoseconds * 1e-9, self._stamp())

    # --- one probe -------------------------------------------------------------------------------
    async def probe(self, joint: str) -> ProbeDecision | ProbeFailure:
        """Probe `joint` where it is now."""
        latest = self._latest
        if latest is None or joint not in latest.names:
            return ProbeFailure(joint, ProbeFailureKind.REJECTED, 'no joint state of it yet: cannot tell where it is')
        if not await self._waits.until(self._client.server_is_ready, self.timeout):
            return ProbeFailure(joint, ProbeFailureKind.REJECTED,
                                f'{self.move_name} not available after {self.timeout:g} s')
        if not await self._waits.until(lambda: self._stopping() or self._handshake.answered(), self.timeout) \
                or self._stopping():
            return ProbeFailure(joint, ProbeFailureKind.REJECTED,
                                f'{self.move_name} answered none of {self._handshake.sent} goals that name no '
                                f'joint within {self.timeout:g} s')
        plan = plan_probe(self.world.joint(joint), float(latest.positions[latest.names.index(joint)]), self.settings)
        program = probe_program(plan)
        answer: object = None
        while True:
            try:
                command = program.send(answer)
            except StopIteration as stop:
                result: ProbeDecision | ProbeFailure = stop.value
                return result
            if isinstance(command, Push):
                answer = await self._motion(joint, command.plan.target, command.plan.speed,
                                            self.settings.motion_timeout, command.plan)
            elif isinstance(command, Return):
                answer = await self._motion(joint, command.target, command.speed, command.timeout, None)
            elif isinstance(command, Settle):
                answer = await self._settle(command)
            else:
                raise TypeError(f'unknown probe command {command!r}')

    async def _motion(self, joint: str, target: float, speed: float, timeout: float, guard: ProbePlan | None) -> Felt:
        """One MoveJoints goal, watched through the joint states; cancelled by the guard or after `timeout`."""
        started = self._now()
        watch = _Watch(joint, guard=guard)
        self._watch = watch
        try:
            goal = MoveJoints.Goal(names=[joint], positions=[float(target)], max_velocity=float(speed))
            sent = self._client.send_goal_async(goal)
            await self._waits.until(lambda: sent.done() or self._stopping(), self.timeout)
            if not sent.done() or self._stopping():
                return self._felt(MotionOutcome.TIMED_OUT, False, watch, None, started,
                                  f'{self.move_name} did not take the goal within {self.timeout:g} s')
            handle = sent.result()
            if not handle.accepted:
                refused: Refusal | None = None

                def heard() -> bool:
                    nonlocal refused
                    refused = self._refusals.of(handle)
                    return refused is not None or self._stopping()

                await self._waits.until(heard)
                if refused is None:
                    return self._felt(MotionOutcome.REJECTED_INVALID, False, watch, None, started,
                                      f'rejected by {self.move_name}; stopped before its reason came')
                return self._felt(refused.outcome, False, watch, None, started, refused.message)
            result_future = handle.get_result_async()
            why = await self._wait_result(result_future, watch, started, timeout)
            if why != 'result':
                handle.cancel_goal_async()
                await self._waits.until(result_future.done, self.timeout)
            response = result_future.result() if result_future.done() else None
            if response is None:
                return self._felt(MotionOutcome.TIMED_OUT, False, watch, None, started,
                                  f'no result from {self.move_name} after cancelling the goal')
            await self._drain()
            outcome = ended(response.status, response.result)
            if why in ('timeout', 'stopping'):
                outcome = MotionOutcome.TIMED_OUT
            achieved = list(response.result.achieved)
            final = float(achieved[0]) if len(achieved) == 1 and math.isfinite(achieved[0]) else None
            return self._felt(outcome, why == 'guard', watch, final, started, response.result.message)
        finally:
            if self._watch is watch:
                self._watch = None

    async def _wait_result(self, result_future: Future, watch: _Watch, started: float, timeout: float) -> str:
        """Wait for the result, the guard, `timeout` of the robot's time, or a stop (STALLED_ROBOT s of wall time
        without a result: the robot's clock stopped)."""
        await self._waits.until(lambda: result_future.done() or watch.tripped or self._stopping()
                                or self._now() - started > timeout, max(timeout, self.timeout, STALLED_ROBOT))
        if result_future.done():
            return 'result'
        if watch.tripped:
            return 'guard'
        return 'stopping' if self._stopping() else 'timeout'

    async def _drain(self) -> None:
        """Wait (at most `timeout` s) until the joint states up to now (ROS time, /clock) have been seen."""
        now = self._now()
        await self._waits.until(lambda: self._stamp() >= now or self._stopping(), self.timeout)

    def _felt(self, outcome: MotionOutcome, guarded: bool, watch: _Watch, final: float | None, started: float,
              message: str) -> Felt:
        """The motion's Felt: its samples plus the reached position as the last one (its effort unknown)."""
        position = list(watch.position)
        effort = list(watch.effort)
        t = list(watch.t)
        ended = self._now()
        if final is not None:
            position.append(final)
            effort.append(math.nan)
            t.append(ended)
        elif position:
            final = position[-1]
        else:
            names, positions = self.configuration()
            final = positions[names.index(watch.index)] if watch.index in names else math.nan
        return Felt(outcome, guarded, np.array(t), np.array(position), np.array(effort), float(final), started,
                    ended, message)

    async def _settle(self, command: Settle) -> Settled:
        """Wait for the joint states to show the joint still for `command.seconds`."""
        watch = _Watch(command.joint, stillness=Stillness(command.seconds))
        started = self._now()
        self._watch = watch
        try:
            await self._waits.until(lambda: watch.settled is not None or self._stopping()
                                    or self._now() - started > command.timeout, max(command.timeout, self.timeout))
        finally:
            if self._watch is watch:
                self._watch = None
        if watch.settled is None:
            return Settled(None, self._now())
        position, t = watch.settled
        return Settled(float(position), float(t))

