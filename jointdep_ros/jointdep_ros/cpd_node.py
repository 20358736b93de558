"""Change points from the wrist F/T signal: per motion of a joint, eq. 10 + Bayesian detection, merged by eq. 7.

The border rule is the explorer's (jointdep_core.changepoint.stream, shared with the batch runner):
joint states are cut into motions of single joints, and every finished motion of a joint that moved
more than two bins re-learns that joint's profile. Its segmentation is published on
jointdep/segments (latched) after every finished motion, with the joint's motion count, so that a
planner can wait for the borders of the motion it just made.

The applied force along the joint (`force_mode`): `effort`, the effort of the moving joint on
joint_states (the wrist wrench projected on the joint by the robot side: fake_pr2, or the
proprioception of a real robot); or `sum`, the six components of the wrench topic summed, as in the
paper's PR2 experiment, averaged over each joint-state interval.
"""

from __future__ import annotations

import math
from collections import deque

from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState

from jointdep_core.changepoint.stream import BorderLearning, LearnedMotion
from jointdep_core.world import World, load_world
from jointdep_msgs.msg import JointSegmentation
from jointdep_node.parameters import (Spec, at_least, declare_all, integer_at_least, non_empty, one_of, positive,
                                      topic_name)
from jointdep_node.qos import sensor_qos, state_qos
from jointdep_node.spinning import spin_node
from jointdep_ros.conversions import segmentation_to_msg

__all__ = ['PARAMETERS', 'CpdNode', 'main']

SEGMENTS = 'jointdep/segments'
# Subscription history: 20 s of a 1 kHz F/T stream, so that a detection run or a burst of replayed
# samples never pushes unread samples out of the queue (a few MB at most).
WRENCH_DEPTH = 20000
STATE_DEPTH = 20000      # 200 s of 100 Hz joint states: 20 s of wall time at 10 x real time
# A stamp this far before the last one starts a new stream (a simulator restart, a looping bag).
NEW_STREAM_JUMP = 1.0

# Every parameter of the node, with its default and check (config/*.yaml and the launch file use these).
PARAMETERS: dict[str, Spec] = {
    'world': Spec('pr2_cabinet', 'built-in world name or world YAML file (joint limits and bins)', non_empty,
                  read_only=True),
    'joint_states_topic': Spec('joint_states', 'positions, velocities and efforts of the furniture joints',
                               topic_name, read_only=True),
    'wrench_topic': Spec('ft/r_gripper_motor', 'geometry_msgs/WrenchStamped of the wrist F/T sensor (force_mode '
                         'sum)', topic_name, read_only=True),
    'force_mode': Spec('effort', 'effort: the moving joint\'s effort on joint_states (the wrench projected on the '
                       'joint); sum: the six wrench components summed (the paper\'s PR2 experiment)',
                       one_of('effort', 'sum'), read_only=True),
    'moving_speed': Spec(0.01, 'a joint faster than this [rad/s or m/s] is moving', positive, read_only=True),
    'settle_time': Spec(0.15, 'seconds all joints must be still before a motion counts as finished', positive,
                        read_only=True),
    'min_samples': Spec(20, 'motions with fewer joint-state samples are counted but not learned from',
                        integer_at_least(2), read_only=True),
    'catch_up_time': Spec(2.0, 'force_mode sum: seconds of joint states held back for wrench samples on their way',
                          positive),
    'warn_period': Spec(5.0, 'seconds between warnings about dropped samples', at_least(0.1)),
}


class CpdNode(Node):
    """Learns every joint's border profile from the motions it sees; publishes it after each motion."""

    def __init__(self) -> None:
        super().__init__('cpd_node')
        params = declare_all(self, PARAMETERS)
        self.world: World = load_world(params['world'])
        self._mode = str(params['force_mode'])
        self._learning = BorderLearning(self.world.joints, min_samples=int(params['min_samples']),
                                        moving_speed=float(params['moving_speed']),
                                        settle_time=float(params['settle_time']))
        self._index = {name: k for k, name in enumerate(self.world.names)}
        self.dropped = {'nonfinite_wrench': 0, 'out_of_order_wrench': 0, 'unknown_joint': 0,
                        'bad_joint_state': 0, 'out_of_order_joint_state': 0}
        self.streams = 0
        self._last_state_t = -math.inf
        self._last_wrench_t = -math.inf
        self._names = list(self.world.names)
        self._positions = [joint.lower for joint in self.world.joints]
        self._held: deque[tuple[float, list[float], list[float], list[float]]] = deque()
        self._wrench_sum = 0.0
        self._wrench_count = 0
        self._wrench_last = 0.0
        self._pub = self.create_publisher(JointSegmentation, SEGMENTS, state_qos(max(64, len(self.world.names))))
        if self._mode == 'sum':
            self.create_subscription(WrenchStamped, params['wrench_topic'], self._on_wrench,
                                     sensor_qos(WRENCH_DEPTH))
        self.create_subscription(JointState, params['joint_states_topic'], self._on_joint_state,
                                 sensor_qos(STATE_DEPTH))
        for name in self.world.names:
            self._publish(name)
        self.get_logger().info(f"learning segments of {', '.join(self.world.names)} from "
                               f"{params['joint_states_topic']} (force {self._mode})")

    # --- input ---------------------------------------------------------------------------------
    def _drop(self, kind: str, detail: str) -> None:
        self.dropped[kind] += 1
        self.get_logger().warning(
            f'dropped {detail}; so far: ' + ', '.join(f'{k} {v}' for k, v in self.dropped.items() if v),
            throttle_duration_sec=float(self.get_parameter('warn_period').value))

    def _on_wrench(self, msg: WrenchStamped) -> None:
        t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        f, m = msg.wrench.force, msg.wrench.torque
        total = f.x + f.y + f.z + m.x + m.y + m.z
        if not math.isfinite(total):
            self._drop('nonfinite_wrench', f'a non-finite wrench sample on {self.get_namespace()} wrench')
            return
        if t <= self._last_wrench_t:
            if t < self._last_wrench_t - NEW_STREAM_JUMP:
                self._last_wrench_t = -math.inf
            else:
                self._drop('out_of_order_wrench', f'a wrench sample stamped {t:.6f} after {self._last_wrench_t:.6f}')
                return
        self._last_wrench_t = t
        self._wrench_sum += total
        self._wrench_count += 1
        self._release()

    def _on_joint_state(self, msg: JointState) -> None:
        t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        count = len(msg.name)
        if (len(msg.position) != count or (msg.velocity and len(msg.velocity) != count)
                or (msg.effort and len(msg.effort) != count)):
            self._drop('bad_joint_state', 'a joint state whose names, positions, velocities and efforts differ '
                       'in length')
            return
        if t <= self._last_state_t:
            if t < self._last_state_t - NEW_STREAM_JUMP:
                self._new_stream(t)
            else:
                self._drop('out_of_order_joint_state', f'a joint state stamped {t:.6f} after {self._last_state_t:.6f}')
                return
        index = self._index
        if msg.name == self._names:
            position, velocity = list(msg.position), list(msg.velocity)
            effort = list(msg.effort) if msg.effort else [math.nan] * count
        else:
            position, velocity, effort = list(self._positions), [0.0] * len(index), [0.0] * len(index)
            seen = 0
            for k, name in enumerate(msg.name):
                j = index.get(name)
                if j is None:
                    continue
                position[j] = msg.position[k]
                velocity[j] = msg.velocity[k] if msg.velocity else math.nan
                effort[j] = msg.effort[k] if msg.effort else math.nan
                seen += 1
            if seen == 0:
                self._drop('unknown_joint', f'a joint state naming none of {", ".join(self.world.names)}')
                return
        if not all(math.isfinite(q) for q in position) or not all(math.isfinite(v) for v in velocity):
            self._drop('bad_joint_state', 'a joint state with a non-finite position or velocity')
            return
        self._last_state_t = t
        self._positions = position
        self._held.append((t, position, velocity, effort))
        self._release()

    def _new_stream(self, t: float) -> None:
        """The clock jumped back: forget the motion in progress and start over at `t`."""
        self.streams += 1
        self.get_logger().warning(f'joint states jumped back to {t:.3f} s from {self._last_state_t:.3f} s: '
                                  'starting a new stream (simulator restart or looping bag?)')
        self._learning.tracker.reset()
        self._held.clear()
        self._last_state_t = -math.inf

    def _release(self) -> None:
        """Feed held joint states to the border learning (sum mode: once the wrench stream has passed them)."""
        while self._held:
            t, position, velocity, effort = self._held[0]
            if self._mode == 'sum':
                newest = self._held[-1][0]
                wait = float(self.get_parameter('catch_up_time').value)
                if self._last_wrench_t < t and newest - t < wait:
                    return
                if self._wrench_count:
                    self._wrench_last = self._wrench_sum / self._wrench_count
                self._wrench_sum, self._wrench_count = 0.0, 0
                effort = [self._wrench_last] * len(effort)
            self._held.popleft()
            for learned in self._learning.add(t, position, velocity, effort):
                self._report(learned)

    def _report(self, learned: LearnedMotion) -> None:
        count = self._learning.motions[learned.joint]
        if learned.learned:
            self.get_logger().info(f'motion {count} of {learned.joint}: {learned.samples} samples, '
                                   f'{learned.change_points} change points')
        else:
            self.get_logger().info(f'motion {count} of {learned.joint} not learned from: {learned.reason}')
        self._publish(learned.joint)

    def _publish(self, joint: str) -> None:
        msg = segmentation_to_msg(self._learning.segmentation(joint), self.get_clock().now().to_msg())
        msg.motions = self._learning.motions[joint]
        self._pub.publish(msg)


def main(args: list[str] | None = None) -> int:
    """Run the change-point node until Ctrl-C."""
    return spin_node('cpd_node', CpdNode, args)
