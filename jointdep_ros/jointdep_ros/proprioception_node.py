"""proprioception_node: furniture joint states from the robot's own joints, for cpd_node and the rest of the graph.

Inputs, as on a PR2 that runs robot_state_publisher and ros2_control: the robot's joint_states, its
URDF on robot_description (latched), the wrist wrench on ft/r_gripper_motor. With the world file's
grasp (which part the gripper holds, where) jointdep_core.kinematics.Proprioception gives, for every
robot joint state, the positions of the furniture joints that carry the held part (forward
kinematics, Pinocchio), their velocities (differences of consecutive positions) and their efforts
(the wrist wrench of the samples since the previous state, hand's weight removed, projected onto
each joint and averaged). They are published as one sensor_msgs/JointState with the robot's stamp
on `furniture_joint_states_topic`; run cpd_node with `force_mode: effort` on it. The two input
streams arrive independently (a 1 kHz stream may lag behind): a state waits until the wrench stream
has passed its stamp before it is published (`FeltStream`), or, when no F/T sample at all has come
for `catch_up_time` of wall time (a stalled or dead sensor), is published with the last effort.
Each stream's stamps are checked as cpd_node checks them (`StreamClock`): a stray stamp is dropped,
and a clock that jumps (a robot or simulator restart, a looping bag) starts the pairing afresh, so
one bad stamp cannot hold every later state back.

Calibration: the first robot joint state after the URDF places the furniture, which is then at
`calibration` (default: every joint at its lower limit, where the world file puts the grasp).
"""

from __future__ import annotations

import math
import struct
import time
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from geometry_msgs.msg import WrenchStamped
from rclpy.exceptions import InvalidHandle
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from jointdep_core.kinematics import FurnitureChain, KinematicsError, Proprioception, RobotModel
from jointdep_core.kinematics.proprioception import HandFrames, WrenchProjector
from jointdep_core.world import World, load_world
from jointdep_node.names import FELT, JOINT_STATES, ROBOT_DESCRIPTION, WRENCH
from jointdep_node.parameters import Spec, declare_all, non_empty, positive, topic_name
from jointdep_node.qos import JOINT_STATE_DEPTH, WRENCH_DEPTH, sensor_qos
from jointdep_node.readiness import Readiness
from jointdep_node.rejections import Rejections
from jointdep_node.spinning import spin_node
from jointdep_ros.cpd_node import PARAMETERS as CPD_PARAMETERS
from jointdep_ros.validation import (
    DEFAULT_MAX_WRENCH, Rejection, RejectionKind, StampVerdict, StreamClock, validate_joint_state, validate_wrench,
)

__all__ = ['PARAMETERS', 'FeltState', 'FeltStream', 'ProprioceptionNode', 'description_qos', 'main',
           'parse_calibration', 'parse_wrench_cdr']

DRAIN = 2000             # F/T samples taken per callback at most


def parse_wrench_cdr(data: bytes) -> tuple[float, tuple[float, ...]] | None:
    """Stamp [s] and (fx, fy, fz, tx, ty, tz) of a little-endian CDR geometry_msgs/WrenchStamped.

    None when the bytes are not that (another encoding, too short) or a value is not finite or beyond
    validation's bounds: the caller then deserializes and validates the message the ordinary way.
    """
    if len(data) < 16 or data[:2] != b'\x00\x01':
        return None
    sec, nanosec, length = struct.unpack_from('<iII', data, 4)
    offset = 16 + length
    offset += (-(offset - 4)) % 8                       # the doubles are 8-aligned from the CDR origin
    if sec < 0 or nanosec >= 1_000_000_000 or len(data) < offset + 48:
        return None
    values = struct.unpack_from('<6d', data, offset)
    if not all(math.isfinite(v) and abs(v) <= DEFAULT_MAX_WRENCH for v in values):
        return None
    return sec + 1e-9 * nanosec, values


def description_qos() -> QoSProfile:
    """robot_description as robot_state_publisher offers it: reliable, transient local, the latest one."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def parse_calibration(text: str, world: World) -> dict[str, float]:
    """`name=value, name=value` -> positions; '' -> {} (lower limits). KinematicsError naming the problem."""
    result: dict[str, float] = {}
    for item in filter(None, (part.strip() for part in text.split(','))):
        name, equals, value = item.partition('=')
        name = name.strip()
        if not equals or name not in world.names:
            raise KinematicsError(f'calibration: {item!r} is not name=value for a joint of {world.name} '
                                  f'({", ".join(world.names)})')
        try:
            result[name] = float(value)
        except ValueError:
            raise KinematicsError(f'calibration: {name}: {value.strip()!r} is not a number') from None
        joint = world.joint(name)
        if not (math.isfinite(result[name]) and joint.lower <= result[name] <= joint.upper):
            raise KinematicsError(f'calibration: {name}={result[name]:g} is outside [{joint.lower:g}, '
                                  f'{joint.upper:g}]')
    return result


def _calibration(value: object) -> str | None:
    """A calibration string's shape (the names are checked against the world at start)."""
    if not isinstance(value, str):
        return 'must be a string name=value, name=value'
    return None


# Every parameter of the node, with its default and check (the launch file and config use these).
PARAMETERS: dict[str, Spec] = {
    'world': Spec('pr2_cabinet', 'built-in world name or world YAML file with a grasp entry', non_empty,
                  read_only=True),
    'robot_joint_states_topic': Spec(JOINT_STATES, "the robot's sensor_msgs/JointState", topic_name,
                                     read_only=True),
    'robot_description_topic': Spec(ROBOT_DESCRIPTION, 'std_msgs/String URDF (transient local)', topic_name,
                                    read_only=True),
    'wrench_topic': Spec(WRENCH, 'geometry_msgs/WrenchStamped of the wrist F/T sensor', topic_name,
                         read_only=True),
    'furniture_joint_states_topic': Spec(FELT, 'sensor_msgs/JointState of the held furniture '
                                         'joints published', topic_name, read_only=True),
    'tool_frame': Spec('r_gripper_tool_frame', 'the URDF frame on the grasp point', non_empty, read_only=True),
    'sensor_frame': Spec('r_wrist_roll_link', 'the URDF frame the wrench is measured in', non_empty,
                         read_only=True),
    'hand_joint': Spec('r_wrist_roll_joint', 'the joint beyond which everything is the hand the sensor carries',
                       non_empty, read_only=True),
    'calibration': Spec('', 'furniture positions at the first robot joint state, "name=value, ..." ("": the '
                        'lower limits)', _calibration, read_only=True),
    'catch_up_time': Spec(3.0, 'wall seconds without any F/T sample after which a state is published without '
                          'the samples of its period', positive, read_only=True),
    'warn_period': CPD_PARAMETERS['warn_period'],
    'stamp_horizon': CPD_PARAMETERS['stamp_horizon'],
}


@dataclass(frozen=True, eq=False)
class FeltState:
    """The held furniture at one robot joint state: stamp [s], positions, velocities, efforts (chain order)."""

    stamp: float
    header: Any
    names: tuple[str, ...]
    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    effort: NDArray[np.float64]


@dataclass
class _Pending:
    """A robot state waiting for the wrench samples of its period."""

    stamp: float
    header: Any
    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    projector: WrenchProjector
    arrived: float


class FeltStream:
    """Pairs each robot joint state with the F/T samples since the previous one; ROS-free, shared by both nodes.

    F/T samples are held until the state whose period they fall in takes them, however far the joint
    state stream lags behind (a starved reader drains the 1 kHz stream in bulk and the joint states one
    by one, so the states can fall seconds of robot time behind); at most `keep` samples (default: as
    many as the subscription's queue holds) when no states come at all.
    """

    def __init__(self, sense: Proprioception, start: dict[str, float], *, keep: int = WRENCH_DEPTH) -> None:
        self.sense = sense
        self.start = start
        self._wrench: deque[tuple[float, ...]] = deque(maxlen=keep)
        self._pending: deque[_Pending] = deque()
        self._last_stamp: float | None = None
        self._last_position: NDArray[np.float64] | None = None
        self._emitted: float | None = None
        self._effort = np.zeros(len(sense.names))
        self.latest_wrench = -math.inf
        self.heard = -math.inf   # when an F/T sample was last taken [s, the clock of `ready`'s `now`]
        self.late = 0       # states released without the wrench samples of their period (the stream lagged)
        self.unfelt = 0     # states whose period the wrench stream passed without a sample (lost on the way)

    def add_state(self, stamp: float, header: Any, robot: dict[str, float], arrived: float) -> float:
        """Take a robot joint state (positions by name) that arrived at `arrived`; the fit residual.

        Raises KinematicsError when the state is unusable (a joint missing from the model, say).
        """
        if not self.sense.calibrated:
            self.sense.calibrate(robot, self.start)
        positions, residual, projector = self.sense.feel(robot)
        current = np.array([positions[name] for name in self.sense.names])
        if self._last_stamp is not None and self._last_position is not None and stamp > self._last_stamp:
            velocity = (current - self._last_position) / (stamp - self._last_stamp)
        else:
            velocity = np.zeros(len(current))
        self._last_stamp, self._last_position = stamp, current
        self._pending.append(_Pending(stamp, header, current, velocity, projector, arrived))
        return residual

    def restart(self) -> int:
        """Forget both streams' samples (a clock jumped: old and new stamps cannot be paired); states dropped.

        The calibration and the last effort stay: the robot and its grasp are the same.
        """
        dropped = len(self._pending)
        self._wrench.clear()
        self._pending.clear()
        self._last_stamp = self._last_position = self._emitted = None
        self.latest_wrench = -math.inf
        return dropped

    def add_wrench(self, stamp: float, force: Any, torque: Any) -> None:
        """Take one F/T sample (sensor frame; force and torque as three numbers each)."""
        self._wrench.append((stamp, force[0], force[1], force[2], torque[0], torque[1], torque[2]))
        if stamp > self.latest_wrench:
            self.latest_wrench = stamp

    @property
    def waiting(self) -> bool:
        """Whether the oldest state waiting for its wrench samples has them now."""
        return bool(self._pending) and self._pending[0].stamp <= self.latest_wrench

    def ready(self, now: float, wait: float) -> list[FeltState]:
        """States whose wrench samples have all come, in order; and those that waited `wait` seconds by `now`
        during which no F/T sample came at all (`heard`: a wrench stream that lags behind is waited for).

        A state's effort is the mean projection of the samples since the previous state; without any,
        the previous effort is repeated.
        """
        out = []
        while self._pending:
            state = self._pending[0]
            if state.stamp > self.latest_wrench and now - max(state.arrived, self.heard) < wait:
                break
            self._pending.popleft()
            since = self._emitted if self._emitted is not None else state.stamp - 0.01
            wrench = self._wrench
            while wrench and wrench[0][0] <= since:        # samples of earlier periods: used already
                wrench.popleft()
            rows = []
            for row in wrench:
                if row[0] > state.stamp:
                    break
                rows.append(row)
            if state.stamp > self.latest_wrench:
                self.late += 1
            elif not rows and self._emitted is not None:
                self.unfelt += 1
            if rows:
                table = np.array(rows)
                self._effort = state.projector.efforts(table[:, 1:4], table[:, 4:7]).mean(axis=0)
            self._emitted = state.stamp
            out.append(FeltState(state.stamp, state.header, self.sense.names, state.position, state.velocity,
                                 self._effort.copy()))
        return out


class ProprioceptionNode(Node):
    """Publishes the held furniture's joint states felt through the robot."""

    def __init__(self) -> None:
        super().__init__('proprioception_node')
        params = declare_all(self, PARAMETERS)
        self.world = load_world(params['world'])
        self._chain = FurnitureChain(self.world)
        self._start = parse_calibration(params['calibration'], self.world)
        self._hand = HandFrames(params['tool_frame'], params['sensor_frame'], params['hand_joint'])
        self._stream: FeltStream | None = None
        self._wait = float(params['catch_up_time'])
        self._warn_period = float(params['warn_period'])
        self._warned: dict[tuple[str, str], float] = {}
        self._state_clock = StreamClock(horizon=float(params['stamp_horizon']))
        self._wrench_clock = StreamClock(horizon=float(params['stamp_horizon']))
        self.rejections = Rejections.of(self)
        self.published = 0
        self._pub = self.create_publisher(JointState, params['furniture_joint_states_topic'], JOINT_STATE_DEPTH)
        self._description_topic = self.create_subscription(
            String, params['robot_description_topic'], self._on_description, description_qos()).topic_name
        self._wrench_subscription = self.create_subscription(WrenchStamped, params['wrench_topic'], self._on_wrench,
                                                             sensor_qos(WRENCH_DEPTH), raw=True)
        self._wrench_topic = self._wrench_subscription.topic_name
        self._state_topic = self.create_subscription(JointState, params['robot_joint_states_topic'],
                                                     self._on_joint_state, sensor_qos(JOINT_STATE_DEPTH)).topic_name
        self._readiness = Readiness(self, description=f'robot_description on {self._description_topic}',
                                    robot=f'robot joint states on {self._state_topic}')
        self.create_timer(0.05, self._flush)
        self.get_logger().info(f"feeling {', '.join(self._chain.names)} of {self.world.name} through "
                               f"{self._hand.tool}; publishing {self._pub.topic_name}")

    def _warn(self, topic: str, text: str, about: str = '') -> None:
        """`topic: text` at most every warn_period per topic and subject (rclpy's own throttle inspects the caller
        on every call: too slow at 1 kHz), so a flood of one problem cannot hide another."""
        now = time.monotonic()
        if now - self._warned.get((topic, about), -math.inf) >= self._warn_period:
            self._warned[(topic, about)] = now
            self.get_logger().warning(f'{topic}: {text}')

    def _stamped(self, clock: StreamClock, topic: str, stamp: float) -> bool:
        """Whether a sample stamped `stamp` is taken; a clock that jumped restarts the pairing of both streams."""
        verdict = clock.check(stamp)
        if isinstance(verdict, Rejection):
            self.rejections.reject(topic, verdict)
            return False
        if verdict is StampVerdict.NEW_STREAM and self._stream is not None:
            dropped = self._stream.restart()
            self.get_logger().warning(f'{topic}: header.stamp jumped to {stamp:.3f} s: starting a new stream '
                                      f'(robot restart or looping bag?); {dropped} states waiting for their F/T '
                                      'samples dropped')
        return True

    def _on_description(self, message: String) -> None:
        """Build the robot's kinematics from its URDF (a new URDF recalibrates at the next joint state)."""
        try:
            sense = Proprioception(RobotModel(message.data), self._chain, self._hand)
        except KinematicsError as exc:
            self.get_logger().error(f'{self._description_topic}: robot_description unusable: {exc}')
            return
        self._stream = FeltStream(sense, self._start)
        self._readiness.met('description')
        self.get_logger().info(f'robot description: {sense.robot}')

    def _on_wrench(self, data: bytes) -> None:
        """F/T samples, taken raw (deserializing each into Python objects costs ~50 us).

        rclpy's executor takes one message per subscription and wait, and a wait costs more than a
        millisecond on a busy machine: at 1 kHz the queue would only grow. So every callback also takes
        what else is queued (at most DRAIN samples), as the executor itself takes them.
        """
        self._take_wrench(data)
        subscription = self._wrench_subscription
        for _ in range(DRAIN):
            try:
                with subscription.handle:
                    taken = subscription.handle.take_message(subscription.msg_type, True)
            except InvalidHandle:
                return
            if taken is None:
                break
            self._take_wrench(taken[0])
        if self._stream is not None:
            self._stream.heard = time.monotonic()
        if self._stream is not None and self._stream.waiting:
            self._flush()

    def _take_wrench(self, data: bytes) -> None:
        """One raw F/T sample into the stream."""
        parsed = parse_wrench_cdr(data)
        if parsed is None:
            sample = validate_wrench(deserialize_message(data, WrenchStamped))
            if isinstance(sample, Rejection):
                self.rejections.reject(self._wrench_topic, sample)
                return
            parsed = sample.stamp, (*sample.force.tolist(), *sample.torque.tolist())
        stamp, values = parsed
        if not self._stamped(self._wrench_clock, self._wrench_topic, stamp):
            return
        if self._stream is not None:
            self._stream.add_wrench(stamp, values[:3], values[3:])

    def _on_joint_state(self, message: JointState) -> None:
        stream = self._stream
        if stream is None:
            self._warn(self._description_topic, 'waiting for robot_description before the first furniture state')
            return
        sample = validate_joint_state(message)
        if isinstance(sample, Rejection):
            self.rejections.reject(self._state_topic, sample)
            return
        robot = sample.as_dict()
        calibrated = stream.sense.calibrated
        try:
            stream.sense.require(robot)            # before its stamp counts: an unusable state is not the stream's
            if not self._stamped(self._state_clock, self._state_topic, float(sample.stamp)):
                return
            residual = stream.add_state(float(sample.stamp), message.header, robot, time.monotonic())
        except KinematicsError as exc:
            self.rejections.reject(self._state_topic, Rejection(RejectionKind.UNUSABLE, str(exc)))
            return
        if not calibrated:
            self.get_logger().info(f'calibrated: {self._start or "lower limits"} at this arm posture')
            self._readiness.met('robot')
        if residual > 1e-3:
            self._warn(self._state_topic, f'the tool frame is {residual:.3g} away from any pose the held part can '
                       'take: has the grasp slipped, or is the calibration wrong?', 'residual')
        self._flush()

    def _flush(self) -> None:
        """Publish the states whose wrench samples are in."""
        if self._stream is None:
            return
        late, unfelt = self._stream.late, self._stream.unfelt
        for felt in self._stream.ready(time.monotonic(), self._wait):
            state = JointState()
            state.header.stamp = felt.header.stamp
            state.name = list(felt.names)
            state.position = felt.position.tolist()
            state.velocity = felt.velocity.tolist()
            state.effort = felt.effort.tolist()
            self._pub.publish(state)
            self.published += 1
        if self._stream.late > late:
            self._warn(self._pub.topic_name, f'{self._stream.late} furniture states so far published without the '
                       f'wrench samples of their period (no F/T sample for {self._wait:g} s): their effort is repeated',
                       'late')
        if self._stream.unfelt > unfelt:
            self._warn(self._pub.topic_name, f'{self._stream.unfelt} furniture states so far had no wrench sample '
                       'in their period although the F/T stream had passed it (samples lost before this node): their '
                       'effort is repeated', 'unfelt')


def main(args: list[str] | None = None) -> int:
    """Run the node until Ctrl-C."""
    return spin_node('proprioception_node', ProprioceptionNode, args)
