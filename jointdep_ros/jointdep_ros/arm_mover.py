"""arm_mover: serves MoveJoints for the furniture joints the gripper holds, by moving the robot's arm.

A goal names furniture joints of the chain that carries the held part (pr2_cabinet: the drawer and
the key). jointdep_core.kinematics.ArmPlanner turns it into an arm trajectory (a key turn: the wrist
roll; a drawer pull: a Cartesian path along the drawer's axis through inverse kinematics), sent on
`trajectory_topic` (trajectory_msgs/JointTrajectory, as ros2_control's joint trajectory controller
takes it). While it runs, proprioception_node's furniture joint states (positions by forward
kinematics, efforts from the wrist wrench projected, the hand's weight removed) are what the
arm_mover feels (one node owns the 1 kHz F/T stream); MotionWatch ends the motion REACHED, or
BLOCKED as soon as the effort on a moving joint exceeds `force_limit` / `torque_limit` (a lock holds
it). A controller that aborts a trajectory on its path tolerance (fake_pr2's, as ros2_control's
`constraints.<joint>.trajectory`) stops a pull on a lock in robot time, before this node's stop
arrives: the arm holds, the joint stays short of its goal, and the motion ends BLOCKED all the same
(the effort felt beyond the limit, or nothing moving for `settle_time` after the planned end).

The hand holds the part rigidly, so an arm that pushed against the furniture (a lock, a joint limit,
friction) keeps the push in the grasp: hand, part and lock yield elastically, and a position hold
fights their relaxation with what its integral term has gathered. So every motion ends with a
release: an empty trajectory holds the arm where it is, and `_RELEASE_HOLDS` more,
`_RELEASE_PERIOD` of robot time apart, hold it where it has yielded to (each drops what the
controller integrated); only then is the result sent, with the positions felt there. Motion time is
the robot's joint-state stamps, so a simulator running faster than real time is followed at its
pace, and one that a busy machine slows down is waited for. A motion is planned from rest: the arm
still converging on the previous target (within tolerance, but moving) would look like the new
motion's start and run its clock before a late trajectory arrives, so a goal first waits until the
arm has been still for `rest_time` (at most `rest_wait` of robot time). The plan starts from the
newest robot joint state and the held part where that state puts it (Proprioception.positions, as
proprioception_node computes it), not from the last felt state: those come later than the robot
states they are of, and one of an older state put a plan's start where the part had been (a turn
after a cancelled one ended 53 mrad beyond its goal). Rest, and the robot time between the release's
holds, count only robot joint states this host received after the last trajectory or hold was sent
(ArmRest): a node behind its robot's stream judged an arm that a cancelled turn had moved 0.11 rad
at rest where the turn began, planned the next turn from there, and the controller aborted it at
once (BLOCKED, as if locked). Robot joint states are queued only `_ROBOT_STATE_DEPTH` deep for the
same reason: the newest is planned from. These waits end on wall time only when the robot's joint
states stop altogether (`timeout`).

Goals are decided at the goal response (jointdep_node.moves): a malformed one (lengths, a repeated
or unknown joint, non-finite), one outside the limits and one sent while another goal is underway
are rejected, the reason published on the action's refusals topic. An accepted goal that comes
before the robot's joint states, its robot_description and the furniture joint states have been
seen (the graph's explorer may start before this node has heard them on a busy machine) waits for
them, at most `timeout` wall seconds. A goal that comes while the previous one is ending (its
outcome decided or its cancel asked for, the arm being released: an explorer that gave up on a
motion sends its next goal at once) is accepted and waits for it, at most `rest_wait` of robot time,
rather than being refused as busy; so does one sent while an accepted goal that has not started
yet is cancelled. An accepted goal ends REACHED, BLOCKED, CANCELLED or TIMED_OUT (no outcome within
`timeout` seconds of wall time, no robot state within `timeout`, the goal before not ended within
`rest_wait`, or no arm path to the target: out of the arm's reach).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from builtin_interfaces.msg import Duration
from rclpy.action.server import ServerGoalHandle
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from jointdep_core.explorer import MotionOutcome
from jointdep_core.kinematics import (
    PR2_RIGHT_ARM, ArmPlanner, ArmStatus, ArmTrajectory, FurnitureChain, KinematicsError, MotionWatch, Proprioception,
    RobotModel,
)
from jointdep_core.kinematics.arm_rest import ArmRest
from jointdep_core.kinematics.proprioception import HandFrames
from jointdep_core.world import load_world
from jointdep_msgs.action import MoveJoints
from jointdep_node.moves import GoalRules, MoveServer, Refusal, finish, refusal
from jointdep_node.names import ARM_MOVE, ARM_TRAJECTORY
from jointdep_node.parameters import Spec, declare_all, non_empty, positive, topic_name
from jointdep_node.qos import sensor_qos
from jointdep_node.readiness import Readiness
from jointdep_node.rejections import Rejections
from jointdep_node.spinning import spin_node
from jointdep_node.waits import Waits
from jointdep_ros.proprioception_node import PARAMETERS as SENSE_PARAMETERS
from jointdep_ros.proprioception_node import description_qos, parse_calibration
from jointdep_ros.validation import (JointRules, NearLimits, Rejection, RejectionKind, StampVerdict, StreamClock,
                                     validate_joint_state)

__all__ = ['PARAMETERS', 'ArmMover', 'main']

_STARTED = 1e-4     # an arm joint this far from the trajectory's start [rad]: the motion is underway
                    # (an arm at rest in the simulation moves less than 1e-7 rad per joint state)
_RELEASE_HOLDS = 3      # holds after the one that ends a motion
_RELEASE_PERIOD = 0.05  # robot seconds between them (a 440 N push in the simulation: < 2 N left, 60 N after one hold)
# robot joint states queued for this node: it plans from the newest one, and a deep queue only lets it fall seconds
# behind the robot (a busy machine: 10 s of 100 Hz states queued, every release waiting that long for a fresh one)
_ROBOT_STATE_DEPTH = 10
_STOPPING = 'arm_mover is shutting down'
_OUTCOMES = {ArmStatus.REACHED: MotionOutcome.REACHED, ArmStatus.BLOCKED: MotionOutcome.BLOCKED,
             ArmStatus.TIMED_OUT: MotionOutcome.TIMED_OUT}

PARAMETERS: dict[str, Spec] = {
    **{name: SENSE_PARAMETERS[name] for name in ('world', 'robot_joint_states_topic', 'robot_description_topic',
                                                 'furniture_joint_states_topic', 'tool_frame', 'sensor_frame',
                                                 'hand_joint', 'calibration', 'warn_period', 'stamp_horizon')},
    'action_name': Spec(ARM_MOVE, 'jointdep_msgs/action/MoveJoints served', topic_name,
                        read_only=True),
    'trajectory_topic': Spec(ARM_TRAJECTORY, 'trajectory_msgs/JointTrajectory of the arm',
                             topic_name, read_only=True),
    'arm_joints': Spec(list(PR2_RIGHT_ARM), 'the arm joints the trajectories move', read_only=True),
    'roll_joint': Spec('r_wrist_roll_joint', 'the wrist roll that turns a joint held on its axis', non_empty,
                       read_only=True),
    'force_limit': Spec(40.0, 'a moving prismatic joint pushed harder than this is blocked [N]', positive),
    'torque_limit': Spec(4.0, 'a moving revolute joint pushed harder than this is blocked [N m]', positive),
    'linear_velocity': Spec(0.15, 'default average speed of a prismatic joint [m/s]', positive),
    'angular_velocity': Spec(1.5, 'default average speed of a revolute joint [rad/s]', positive),
    'linear_tolerance': Spec(1e-3, 'a prismatic joint within this of its target has reached it [m]', positive),
    'angular_tolerance': Spec(math.radians(0.5), 'a revolute joint within this has reached it [rad]', positive),
    'settle_time': Spec(0.5, 'time after the trajectory to come within tolerance [s]', positive),
    'block_time': Spec(0.02, 'how long the effort must stay beyond its limit to count as blocked [s]', positive),
    'timeout': Spec(120.0, 'wall seconds a motion may take before it is given up', positive),
    'feedback_period': Spec(0.1, 'wall seconds between feedback messages', positive, read_only=True),
    'rest_time': Spec(0.05, 'robot seconds the arm must be still (1e-4 rad) before a motion is planned', positive),
    'rest_wait': Spec(5.0, 'robot seconds a goal waits for the arm to come to rest before it is planned anyway',
                      positive),
}


@dataclass
class _Motion:
    """The motion underway: its watch, where the arm starts, its end event, its goal, the robot stamp it started.

    Time runs from the first robot joint state in which the arm has left its start (a trajectory may
    reach the controller late on a busy machine; only then does the motion's clock start).
    """

    watch: MotionWatch
    first: dict[str, float]
    done: bool
    handle: ServerGoalHandle
    start: float | None = None
    ending: bool = False       # the goal's loop is over: the arm is being released

    @property
    def over(self) -> bool:
        """Whether the motion is ending: its outcome decided, its cancel asked for, or its arm being released."""
        return self.ending or self.done or self.handle.is_cancel_requested


class ArmMover(Node):
    """MoveJoints for held furniture joints, carried out by the arm."""

    def __init__(self) -> None:
        super().__init__('arm_mover')
        params = declare_all(self, PARAMETERS)
        self.world = load_world(params['world'])
        self._chain = FurnitureChain(self.world)
        self._start = parse_calibration(params['calibration'], self.world)
        self._hand = HandFrames(params['tool_frame'], params['sensor_frame'], params['hand_joint'])
        self._arm = tuple(params['arm_joints'])
        self._roll = params['roll_joint']
        self._sense: Proprioception | None = None
        self._planner: ArmPlanner | None = None
        self._robot: dict[str, float] | None = None
        self._robot_stamp = 0.0
        self._robot_streams = 0            # robot clock jumps seen: robot time does not run across one
        self._rest = ArmRest(_STARTED)     # on robot states received after the last trajectory or hold sent
        self._waits = Waits(self)          # checked at every robot and furniture state
        self._felt: dict[str, float] = {}
        self._efforts: dict[str, float] = {}
        self._motion: _Motion | None = None
        self._accepted = False             # a goal was accepted and has no handle yet
        self._preparing: ServerGoalHandle | None = None    # the goal waiting for its inputs and the arm's rest
        self._goal_rules = GoalRules({name: self._chain.limits(name) for name in self._chain.names},
                                     f'the gripper holds {self._chain.grasp.joint} and moves '
                                     f'{", ".join(self._chain.names)}')
        self._stopping = False             # shutting down: a stopped arm is held, not released
        # felt positions far outside the limits are refused, near them kept as felt: clipping them made 2 of 7
        # runs of the whole-PR2 test beside a busy machine end a motion BLOCKED or short (0 of 9 without)
        self._felt_rules = JointRules(known=frozenset(self._chain.names),
                                      limits={name: self._chain.limits(name) for name in self._chain.names},
                                      near_limits=NearLimits.KEEP)
        self.rejections = Rejections.of(self)
        self._robot_clock = StreamClock(horizon=float(params['stamp_horizon']))
        self._felt_clock = StreamClock(horizon=float(params['stamp_horizon']))
        self._feedback_period = float(params['feedback_period'])
        self._trajectories = self.create_publisher(JointTrajectory, params['trajectory_topic'], 10)
        self.create_subscription(String, params['robot_description_topic'], self._on_description, description_qos())
        self._robot_topic = self.create_subscription(JointState, params['robot_joint_states_topic'],
                                                     self._on_joint_state, sensor_qos(_ROBOT_STATE_DEPTH)).topic_name
        self._felt_topic = self.create_subscription(JointState, params['furniture_joint_states_topic'], self._on_felt,
                                                    sensor_qos(1000)).topic_name
        self._readiness = Readiness(
            self, description=f"robot_description on {self.resolve_topic_name(params['robot_description_topic'])}",
            robot=f'robot joint states on {self._robot_topic}',
            felt=f'furniture joint states of {", ".join(self._chain.names)} on {self._felt_topic}')
        self._server = MoveServer(self, params['action_name'], self._execute, self._decide,
                                  handle_accepted_callback=self._on_accepted)
        self.get_logger().info(f"serving {params['action_name']} for {', '.join(self._chain.names)} of "
                               f"{self.world.name}: trajectories on {self._trajectories.topic_name}")

    def _param(self, name: str) -> float:
        return float(self.get_parameter(name).value)

    def _take(self, clock: StreamClock, topic: str, stamp: float) -> StampVerdict | None:
        """The verdict on a sample's stamp, or None (dropped and counted) for a stray one."""
        verdict = clock.check(stamp)
        if isinstance(verdict, Rejection):
            self.rejections.reject(topic, verdict)
            return None
        if verdict is StampVerdict.NEW_STREAM:
            self.get_logger().warning(f'{topic}: header.stamp jumped to {stamp:.3f} s: starting a new stream '
                                      '(robot restart or looping bag?)')
        return verdict

    # ------------------------------------------------------------------ sensing

    def _on_description(self, message: String) -> None:
        try:
            sense = Proprioception(RobotModel(message.data), self._chain, self._hand)
            planner = ArmPlanner(sense, self._arm, self._roll)
        except KinematicsError as exc:
            self.get_logger().error(f'robot_description unusable: {exc}')
            return
        self._sense, self._planner = sense, planner
        self._readiness.met('description')
        self._waits.check()

    def _on_joint_state(self, message: JointState, info: Mapping[str, int | None]) -> None:
        """The robot's joints: where trajectories start from (and, the first time, the calibration)."""
        received = info['received_timestamp'] or time.time_ns()    # an rmw that gives none: when it is taken
        sample = validate_joint_state(message)
        if isinstance(sample, Rejection):
            self.rejections.reject(self._robot_topic, sample)
            return
        if self._sense is None:
            return
        robot = sample.as_dict()
        try:
            self._sense.require(robot)         # before its stamp counts: an unusable state is not the stream's
            verdict = self._take(self._robot_clock, self._robot_topic, float(sample.stamp))
            if verdict is None:
                return
            if verdict is StampVerdict.NEW_STREAM:
                self._clock_jumped()
            if not self._sense.calibrated:
                self._sense.calibrate(robot, self._start)
        except KinematicsError as exc:
            self.rejections.reject(self._robot_topic, Rejection(RejectionKind.UNUSABLE, str(exc)))
            return
        self._robot, self._robot_stamp = robot, float(sample.stamp)
        self._readiness.met('robot')
        self._rest.observe(self._robot_stamp, received, {name: robot[name] for name in self._arm if name in robot})
        motion = self._motion
        if motion is not None and motion.start is None and any(
                abs(robot.get(name, value) - value) > _STARTED for name, value in motion.first.items()):
            motion.start = float(sample.stamp)
        self._waits.check()

    def _on_felt(self, message: JointState) -> None:
        """The held furniture as proprioception_node feels it: the motion's watch sees each state."""
        sample = validate_joint_state(message, self._felt_rules)
        if isinstance(sample, Rejection):
            self.rejections.reject(self._felt_topic, sample)
            return
        if self._take(self._felt_clock, self._felt_topic, float(sample.stamp)) is None:
            return
        efforts = sample.efforts if sample.efforts is not None else [0.0] * len(sample.names)
        self._felt = sample.as_dict()
        self._efforts = dict(zip(sample.names, [float(value) for value in efforts]))
        if set(self._felt) == set(self._chain.names):
            self._readiness.met('felt')
        motion = self._motion
        if motion is not None and motion.start is not None and float(sample.stamp) >= motion.start and \
                motion.watch.update(float(sample.stamp) - motion.start, self._felt, self._efforts) \
                is not ArmStatus.MOVING:
            motion.done = True
        self._waits.check()

    def _clock_jumped(self) -> None:
        """The robot's clock jumped: robot time since a motion began or the arm came to rest means nothing now,
        so a motion underway ends TIMED_OUT and rest is measured again."""
        self._rest.restart()
        self._robot_streams += 1
        motion = self._motion
        if motion is not None and not motion.over:
            motion.watch.status = ArmStatus.TIMED_OUT
            motion.watch.message = 'the robot clock jumped during the motion (robot restart?)'
            motion.done = True

    # ------------------------------------------------------------------ MoveJoints

    def _busy(self) -> bool:
        """A goal is underway: accepted, preparing (unless its cancel was asked for: a goal sent right after it
        waits for it) or moving (not ending)."""
        preparing = self._preparing is not None and not self._preparing.is_cancel_requested
        return self._accepted or preparing or (self._motion is not None and not self._motion.over)

    def _decide(self, goal: MoveJoints.Goal) -> Refusal | None:
        """Why a goal is rejected (jointdep_node.moves.refusal), or None: then it is accepted and others are busy."""
        refused = refusal(goal, self._goal_rules, busy=self._busy())
        if refused is None:
            self._accepted = True
        return refused

    def _on_accepted(self, handle: ServerGoalHandle) -> None:
        """The accepted goal is preparing from now on (its cancel, however soon, frees the server), and runs."""
        self._accepted, self._preparing = False, handle
        handle.execute()

    async def _wait_ready(self) -> str | None:
        """Wait (at most `timeout`) for the inputs a plan needs; why not, if they did not come."""
        ready = self._readiness
        if await self._waits.until(lambda: self._stopping or ready.ready, self._param('timeout')) and ready.ready:
            return None
        return f"not ready within {self._param('timeout'):g} s: waiting for {'; '.join(ready.waiting)}"

    def _at_rest(self) -> bool:
        """The arm has been still for rest_time of robot time in states received after the last command."""
        return self._rest.resting(self._param('rest_time'))

    async def _wait_robot(self, seconds: float, ready: Callable[[], bool] = lambda: False) -> bool:
        """Wait until `ready()` or `seconds` of robot time (joint-state stamps) have passed.

        False when that much robot time did not pass within `timeout` wall seconds (the robot's joint states
        stopped), or on shutdown. A robot clock that jumps ends the wait (the time passed is not known).
        """
        begin, stream = self._robot_stamp, self._robot_streams
        return await self._waits.until(lambda: self._stopping or ready() or self._robot_stamp - begin >= seconds
                                       or self._robot_streams != stream, self._param('timeout')) and not self._stopping

    async def _release(self) -> None:
        """Keep no push in the grasp after a motion: hold the arm, then again _RELEASE_PERIOD apart.

        The period is robot time in states received after the hold before (ArmRest), and rest is measured
        again from the last hold on: the arm may yield to it, and a state from before it would be planned from.
        """
        self._send(None)
        for _ in range(_RELEASE_HOLDS):
            if not await self._wait_robot(math.inf, lambda: self._rest.since_command >= _RELEASE_PERIOD):
                if not self._stopping:
                    self.get_logger().warning(f'the arm was held but not released (robot time did not advance '
                                              f"{_RELEASE_PERIOD:g} s within {self._param('timeout'):g} s)")
                break
            self._send(None)

    def _send(self, trajectory: ArmTrajectory | None) -> None:
        """Publish an arm trajectory (from now); None: an empty one, which holds the arm where it is."""
        message = JointTrajectory()
        message.joint_names = list(self._arm)
        if trajectory is not None:
            for t, row in zip(trajectory.times[1:], trajectory.positions[1:]):
                point = JointTrajectoryPoint()
                point.positions = row.tolist()
                seconds = int(t)
                point.time_from_start = Duration(sec=seconds, nanosec=int(round((t - seconds) * 1e9)))
                message.points.append(point)
        self._trajectories.publish(message)
        self._rest.commanded(time.time_ns())

    async def _prepare(self, handle: ServerGoalHandle, names: list[str],
                 positions: list[float]) -> ArmTrajectory | tuple[MotionOutcome, str]:
        """The trajectory of an accepted goal, planned from rest once the goal before has ended and the inputs
        have come; else the goal's outcome and why."""
        if self._motion is not None:          # the goal before is ending: wait for it
            await self._wait_robot(self._param('rest_wait'), lambda: self._motion is None)
            if self._motion is not None:
                return MotionOutcome.TIMED_OUT, (f"the motion before did not end within "
                                                 f"{self._param('rest_wait'):g} s of robot time")
        missing = await self._wait_ready()
        if missing is not None:
            return MotionOutcome.TIMED_OUT, missing
        await self._wait_robot(self._param('rest_wait'), lambda: self._at_rest() or handle.is_cancel_requested)
        if self._stopping:
            return MotionOutcome.TIMED_OUT, _STOPPING
        if handle.is_cancel_requested:
            # cancelled before it started: a goal sent after it, waiting too, must not find it moving
            return MotionOutcome.CANCELLED, 'cancelled by the client before it started'
        if not self._at_rest():
            self.get_logger().warning(f"the arm did not come to rest within {self._param('rest_wait'):g} s of "
                                      'robot time: planning from where it is', throttle_duration_sec=5.0)
        assert self._planner is not None and self._robot is not None
        speed = handle.request.max_velocity if handle.request.max_velocity > 0.0 else None
        try:
            # the held part where this robot state puts it (proprioception_node's felt states come later than
            # the robot states they are of: one of an older state put a plan's start where the part was)
            furniture, _ = self._planner.sense.positions(self._robot, near=self._felt)
            return self._planner.plan(self._robot, furniture, dict(zip(names, positions)),
                                      linear_velocity=speed or self._param('linear_velocity'),
                                      angular_velocity=speed or self._param('angular_velocity'))
        except KinematicsError as exc:
            return MotionOutcome.TIMED_OUT, f"out of the arm's reach: {exc}"

    async def _execute(self, handle: ServerGoalHandle) -> MoveJoints.Result:
        names, positions = list(handle.request.names), [float(v) for v in handle.request.positions]
        try:
            prepared = await self._prepare(handle, names, positions)
        finally:
            if self._preparing is handle:
                self._preparing = None
        if isinstance(prepared, ArmTrajectory):
            watch = MotionWatch(prepared, revolute=dict(zip(self._chain.names, self._chain.revolute)),
                                force_limit=self._param('force_limit'), torque_limit=self._param('torque_limit'),
                                linear_tolerance=self._param('linear_tolerance'),
                                angular_tolerance=self._param('angular_tolerance'),
                                settle_time=self._param('settle_time'), block_time=self._param('block_time'))
            first = dict(zip(prepared.joints, prepared.positions[0].tolist()))
            still = bool(abs(prepared.positions[-1] - prepared.positions[0]).max() < _STARTED)
            moving = self._motion = _Motion(watch, first, False, handle, self._robot_stamp if still else None)
            self._send(prepared)
        felt = dict(self._felt)
        if not isinstance(prepared, ArmTrajectory):
            outcome, reason = prepared
            if outcome is not MotionOutcome.CANCELLED:
                self.get_logger().warning(f'MoveJoints {dict(zip(names, positions))} not started: {reason}')
            return finish(handle, outcome, [felt.get(n, math.nan) for n in names], reason)
        cancelled = timed_out = False
        limit = self._param('timeout')
        deadline = time.monotonic() + limit
        try:
            while not await self._waits.until(lambda: moving.done or handle.is_cancel_requested,
                                              self._feedback_period) or not moving.done:
                if handle.is_cancel_requested:
                    cancelled = True
                    break
                if time.monotonic() >= deadline:
                    timed_out = True
                    break
                current = [self._felt.get(n, math.nan) for n in names]
                handle.publish_feedback(MoveJoints.Feedback(current=current))
        finally:
            motion = self._motion               # still set while releasing: other goals wait
            if motion is not None:
                motion.ending = True
            await self._release()
            self._motion = None
            self._waits.check()
            felt = dict(self._felt)
        watch = motion.watch if motion is not None else None
        achieved = [felt.get(n, math.nan) for n in names]
        if cancelled:
            return finish(handle, MotionOutcome.CANCELLED, achieved, 'cancelled by the client')
        if timed_out or watch is None:
            return finish(handle, MotionOutcome.TIMED_OUT, achieved,
                          f'no outcome after {limit:g} s (are robot joint states arriving?)')
        self.get_logger().info(f'MoveJoints {dict(zip(names, positions))}: {watch.status.value} {watch.message}'
                               .rstrip())
        return finish(handle, _OUTCOMES[watch.status], achieved, watch.message)

    async def stop(self) -> bool:
        """A stop signal: end the motion in progress TIMED_OUT (the arm held, not released), and every goal
        waiting to start; whether a goal was pending (its result is sent once this returns)."""
        self._stopping = True
        if self._motion is not None:
            self._motion.watch.status = ArmStatus.TIMED_OUT
            self._motion.watch.message = _STOPPING
            self._motion.done = True
        pending = self._accepted or self._preparing is not None or self._motion is not None
        await self._waits.until(lambda: not (self._accepted or self._preparing is not None or self._motion is not None))
        return pending


def main(args: list[str] | None = None) -> int:
    """Run the arm mover until Ctrl-C."""
    return spin_node('arm_mover', ArmMover, args, on_stop=ArmMover.stop)
