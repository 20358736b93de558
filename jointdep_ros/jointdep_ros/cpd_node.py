"""Change points from the wrist F/T stream: per motion of a joint, eq. 10 + Bayesian detection, merged by eq. 7.

Wrench samples (1 kHz) are attributed by their stamps to the joint that moves in /joint_states
(100 Hz). A motion ends when every joint has been still for `settle_time` or another joint starts to
move; once the wrench stream has caught up with its end (the two topics arrive independently), its
samples, with positions and velocities interpolated at the wrench stamps, go to that joint's
JointProfileLearner and the joint's new segmentation is published on /jointdep/segments (latched).
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState

from jointdep_core.changepoint import ChangePointError, JointProfileLearner, applied_force
from jointdep_core.world import World, load_world
from jointdep_msgs.msg import JointSegmentation
from jointdep_ros.conversions import segmentation_to_msg
from jointdep_ros.parameters import Spec, at_least, declare_all, non_empty, one_of, positive, topic_name
from jointdep_ros.qos import sensor_qos, state_qos
from jointdep_ros.spinning import spin_node

__all__ = ['PARAMETERS', 'CpdNode', 'main']

SEGMENTS = '/jointdep/segments'
# Subscription history: 20 s of a 1 kHz F/T stream, so that a detection run or a burst of replayed
# samples never pushes unread samples out of the queue (a few MB at most).
WRENCH_DEPTH = 20000

# Every parameter of the node, with its default and check (config/*.yaml and the launch file use these).
PARAMETERS: dict[str, Spec] = {
    'world': Spec('pr2_cabinet', 'built-in world name or world YAML file (joint limits and bins)', non_empty,
                  read_only=True),
    'joint_states_topic': Spec('/joint_states', 'positions and velocities of the furniture joints', topic_name,
                               read_only=True),
    'wrench_topic': Spec('/ft/r_gripper_motor', 'geometry_msgs/WrenchStamped of the wrist F/T sensor', topic_name,
                         read_only=True),
    'force_mode': Spec('sum', "sum: the six wrench components summed (the paper's PR2 experiment); effort: the "
                       'effort of the moving joint on /joint_states (a projection, if the robot provides one)',
                       one_of('sum', 'effort'), read_only=True),
    'moving_speed': Spec(0.01, 'a joint faster than this [rad/s or m/s] is moving', positive),
    'settle_time': Spec(0.15, 'seconds all joints must be still before a motion counts as finished', positive),
    'min_samples': Spec(50, 'motions with fewer force samples are ignored', at_least(2)),
    'buffer_time': Spec(120.0, 'seconds of samples kept for one motion at most', positive, read_only=True),
    'catch_up_time': Spec(2.0, 'seconds a finished motion waits for wrench samples still on their way', positive),
    'warn_period': Spec(5.0, 'seconds between warnings about dropped samples', positive),
}


@dataclass
class _Motion:
    """The samples of the motion of one joint so far."""

    joint: str
    start: float
    still_since: float | None = None
    state_t: list[float] = field(default_factory=list)
    state_q: list[float] = field(default_factory=list)
    state_v: list[float] = field(default_factory=list)
    state_effort: list[float] = field(default_factory=list)


class CpdNode(Node):
    """Learns every joint's border profile from the motions it sees; publishes it after each motion."""

    def __init__(self) -> None:
        super().__init__('cpd_node')
        params = declare_all(self, PARAMETERS)
        self.world: World = load_world(params['world'])
        self._mode = str(params['force_mode'])
        self._learners = {joint.name: JointProfileLearner(joint) for joint in self.world.joints}
        self._buffer_time = float(params['buffer_time'])
        self.dropped = {'nonfinite_wrench': 0, 'out_of_order_wrench': 0, 'unknown_joint': 0,
                        'bad_joint_state': 0, 'out_of_order_joint_state': 0, 'failed_motion': 0}
        self.motions = 0
        self._wrench: deque[tuple[float, float, float, float, float, float, float]] = deque()
        self._pending: list[tuple[_Motion, float]] = []
        self._last_wrench_t = -math.inf
        self._last_state_t = -math.inf
        self._motion: _Motion | None = None
        self._pub = self.create_publisher(JointSegmentation, SEGMENTS, state_qos(max(64, len(self.world.names))))
        self.create_subscription(WrenchStamped, params['wrench_topic'], self._on_wrench, sensor_qos(WRENCH_DEPTH))
        self.create_subscription(JointState, params['joint_states_topic'], self._on_joint_state,
                                 sensor_qos(WRENCH_DEPTH // 10))
        self.create_timer(0.05, self._process_pending)
        for name in self.world.names:
            self._publish(name)
        self.get_logger().info(f"learning segments of {', '.join(self.world.names)} from "
                               f"{params['wrench_topic']} (force {self._mode})")

    # --- input ---------------------------------------------------------------------------------
    def _drop(self, kind: str, detail: str) -> None:
        self.dropped[kind] += 1
        self.get_logger().warning(
            f'dropped {detail}; so far: ' + ', '.join(f'{k} {v}' for k, v in self.dropped.items() if v),
            throttle_duration_sec=float(self.get_parameter('warn_period').value))

    def _on_wrench(self, msg: WrenchStamped) -> None:
        t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        f, m = msg.wrench.force, msg.wrench.torque
        values = (f.x, f.y, f.z, m.x, m.y, m.z)
        if not all(math.isfinite(v) for v in values):
            self._drop('nonfinite_wrench', 'a non-finite wrench sample')
            return
        if t <= self._last_wrench_t:
            self._drop('out_of_order_wrench', f'a wrench sample stamped {t:.6f} after {self._last_wrench_t:.6f}')
            return
        self._last_wrench_t = t
        if self._mode == 'sum':
            self._wrench.append((t, *values))
            while self._wrench and self._wrench[0][0] < t - self._buffer_time:
                self._wrench.popleft()

    def _on_joint_state(self, msg: JointState) -> None:
        t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        if len(msg.name) != len(msg.position) or (msg.velocity and len(msg.velocity) != len(msg.name)):
            self._drop('bad_joint_state', 'a joint state whose names, positions and velocities differ in length')
            return
        if t <= self._last_state_t:
            self._drop('out_of_order_joint_state', f'a joint state stamped {t:.6f} after {self._last_state_t:.6f}')
            return
        self._last_state_t = t
        speeds: dict[str, tuple[float, float, float]] = {}
        for index, name in enumerate(msg.name):
            if name not in self._learners:
                self._drop('unknown_joint', f'joint state of unknown joint {name!r}')
                continue
            q = msg.position[index]
            v = msg.velocity[index] if msg.velocity else math.nan
            e = msg.effort[index] if len(msg.effort) == len(msg.name) else math.nan
            if not math.isfinite(q):
                self._drop('bad_joint_state', f'a non-finite position of {name!r}')
                continue
            speeds[name] = (q, v, e)
        self._track(t, speeds)

    # --- motions -------------------------------------------------------------------------------
    def _track(self, t: float, states: dict[str, tuple[float, float, float]]) -> None:
        threshold = float(self.get_parameter('moving_speed').value)
        moving = {n: abs(v) for n, (_, v, _) in states.items() if math.isfinite(v) and abs(v) > threshold}
        motion = self._motion
        if motion is not None and moving and motion.joint not in moving:
            self._finish()
            motion = None
        if motion is None:
            if not moving:
                return
            joint = max(moving, key=lambda n: moving[n])
            motion = self._motion = _Motion(joint, t)
        if motion.joint in states:
            q, v, e = states[motion.joint]
            motion.state_t.append(t)
            motion.state_q.append(q)
            motion.state_v.append(v)
            motion.state_effort.append(e)
        if moving:
            motion.still_since = None
        elif motion.still_since is None:
            motion.still_since = t
        elif t - motion.still_since >= float(self.get_parameter('settle_time').value):
            self._finish()
        elif t - motion.start > self._buffer_time:
            self._finish()

    def _finish(self) -> None:
        motion, self._motion = self._motion, None
        if motion is not None and len(motion.state_t) >= 2:
            self._pending.append((motion, time.monotonic()))
            self._process_pending()

    def _process_pending(self) -> None:
        """Run the detector on finished motions whose wrench samples have all arrived (or waited long enough)."""
        wait = float(self.get_parameter('catch_up_time').value)
        now = time.monotonic()
        while self._pending:
            motion, finished_at = self._pending[0]
            if self._mode == 'sum' and self._last_wrench_t < motion.state_t[-1] and now - finished_at < wait:
                return
            self._pending.pop(0)
            self._learn(motion)

    def _samples(self, motion: _Motion) -> tuple[np.ndarray, np.ndarray]:
        """Times and applied force of the motion's samples."""
        state_t = np.array(motion.state_t)
        if self._mode != 'sum':
            return state_t, np.array(motion.state_effort)
        first, last = state_t[0], state_t[-1]
        rows = np.array([w for w in self._wrench if first <= w[0] <= last]).reshape(-1, 7)
        keep_from = self._motion.start if self._motion is not None else last
        while self._wrench and self._wrench[0][0] < keep_from:
            self._wrench.popleft()
        return rows[:, 0], applied_force(rows[:, 1:], mode='sum')

    def _learn(self, motion: _Motion) -> None:
        t, force = self._samples(motion)
        if t.size < int(self.get_parameter('min_samples').value):
            self.get_logger().info(f'motion of {motion.joint} ignored: {t.size} force samples')
            return
        state_t = np.array(motion.state_t)
        position = np.interp(t, state_t, np.array(motion.state_q))
        velocity = np.interp(t, state_t, np.array(motion.state_v))
        try:
            changes = self._learners[motion.joint].add_motion(t, position, velocity, force)
        except ChangePointError as exc:
            self._drop('failed_motion', f'a motion of {motion.joint}: {exc}')
            return
        self.motions += 1
        self.get_logger().info(
            f'motion {self.motions} of {motion.joint}: {t.size} samples over {t[-1] - t[0]:.2f} s, '
            f'{len(changes.change_points)} change points')
        self._publish(motion.joint)

    def _publish(self, joint: str) -> None:
        self._pub.publish(segmentation_to_msg(self._learners[joint].segmentation(),
                                              self.get_clock().now().to_msg()))


def main(args: list[str] | None = None) -> int:
    """Run the change-point node until Ctrl-C."""
    return spin_node('cpd_node', CpdNode, args)
