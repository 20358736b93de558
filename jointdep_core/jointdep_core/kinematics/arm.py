"""Moving furniture joints with the arm that holds them: trajectories for the arm, and watching a motion's outcome.

`ArmPlanner.plan` turns furniture targets into an arm joint trajectory: the chain's positions are
interpolated from where they are to the targets (smoothstep in time, at most `max_velocity` on
average, 1.5 times that at the peak), and each waypoint's grasp-frame pose becomes arm joint positions.
A revolute joint whose axis is the wrist roll's axis within `_ALIGNED` (a key held on its axis) is
turned by the wrist roll: each waypoint starts from the previous one with the roll turned on, and
inverse kinematics from there absorbs the misalignment (a correction of the order of the axis error
times the turn, not a new path through the arm's redundancy); anything else (a drawer pulled along
its axis) is a Cartesian path through inverse kinematics. Both keep the tool where it is relative to
the grasp frame (the offset an elastic grasp has at the start rides along, it is not pushed out).
`MotionWatch` decides from the felt positions and efforts when a motion is reached, blocked (the
effort on a moving joint beyond its limit: a lock holds it; or short of the goal after the planned
end with nothing moving for the settle time) or timed out.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from jointdep_core.kinematics.errors import KinematicsError
from jointdep_core.kinematics.proprioception import Proprioception
from jointdep_core.kinematics.robot import Pose

__all__ = ['PR2_RIGHT_ARM', 'ArmPlanner', 'ArmStatus', 'ArmTrajectory', 'MotionWatch']

PR2_RIGHT_ARM = ('r_shoulder_pan_joint', 'r_shoulder_lift_joint', 'r_upper_arm_roll_joint', 'r_elbow_flex_joint',
                 'r_forearm_roll_joint', 'r_wrist_flex_joint', 'r_wrist_roll_joint')
# a joint axis within this angle of the roll axis [rad] and this close to the tool point [m] is turned by the roll:
# the held arm tilts by a few urad elastically, and a grasp is placed to a few mrad; a turn of at most pi about
# an axis 5 mrad off needs a correction of at most 10 mrad / 5 mm at the tool
_ALIGNED = 5e-3
_ON_AXIS = 5e-3
_STEP_TIME = 0.02        # waypoint spacing in time [s]
_MIN_DURATION = 0.2      # shortest motion [s]


class ArmStatus(enum.Enum):
    """Where a watched motion stands."""

    MOVING = 'moving'
    REACHED = 'reached'
    BLOCKED = 'blocked'
    TIMED_OUT = 'timed_out'


@dataclass(frozen=True, eq=False)
class ArmTrajectory:
    """Arm joint positions [rad] at times [s] after the start, and what they do to the furniture."""

    joints: tuple[str, ...]
    times: NDArray[np.float64]          # (n,)
    positions: NDArray[np.float64]      # (n, joints)
    furniture: tuple[dict[str, float], dict[str, float]]   # chain positions at the start and the goal
    roll_only: bool

    @property
    def duration(self) -> float:
        """Time of the last waypoint [s]."""
        return float(self.times[-1])


class ArmPlanner:
    """Plans arm trajectories that move the held furniture joints."""

    def __init__(self, proprioception: Proprioception, arm: Sequence[str] = PR2_RIGHT_ARM,
                 roll: str = 'r_wrist_roll_joint') -> None:
        if roll not in arm:
            raise KinematicsError(f'the roll joint {roll!r} is not one of the arm joints {", ".join(arm)}')
        self.sense = proprioception
        self.arm = tuple(arm)
        self.roll = roll

    def check(self, targets: Mapping[str, float]) -> None:
        """KinematicsError unless every target names a chain joint and lies inside its limits."""
        for name, value in targets.items():
            lower, upper = self.sense.chain.limits(name)
            if not (math.isfinite(value) and lower - 1e-9 <= value <= upper + 1e-9):
                raise KinematicsError(f'{name}: target {value!r} is outside its limits [{lower:g}, {upper:g}]')

    def _roll_sign(self, robot: Mapping[str, float], furniture: Mapping[str, float], moving: Sequence[str]) -> float:
        """+1 / -1 when the moving joints are one revolute joint on the wrist roll's axis, else 0."""
        if len(moving) != 1:
            return 0.0
        index = self.sense.chain.names.index(moving[0])
        if not self.sense.chain.revolute[index]:
            return 0.0
        column = self.sense.chain.jacobian(furniture)[:, index]
        rotation = self.sense.tool_in_world(robot)[0]
        roll_axis = rotation[:, 0]
        if np.linalg.norm(column[:3]) > _ON_AXIS or np.linalg.norm(np.cross(column[3:], roll_axis)) > _ALIGNED:
            return 0.0
        return float(np.sign(column[3:] @ roll_axis))

    def plan(self, robot: Mapping[str, float], furniture: Mapping[str, float], targets: Mapping[str, float], *,
             linear_velocity: float, angular_velocity: float) -> ArmTrajectory:
        """The arm trajectory that brings the chain from `furniture` to `targets` (others stay where they are)."""
        self.check(targets)
        start = {name: float(furniture[name]) for name in self.sense.chain.names}
        goal = dict(start)
        goal.update({name: float(value) for name, value in targets.items()})
        moving = [name for name in start if abs(goal[name] - start[name]) > 0.0]
        duration = _MIN_DURATION
        for name in moving:
            speed = angular_velocity if self.sense.chain.revolute[self.sense.chain.names.index(name)] \
                else linear_velocity
            duration = max(duration, 1.5 * abs(goal[name] - start[name]) / speed)
        count = max(2, math.ceil(duration / _STEP_TIME) + 1)
        times = np.linspace(0.0, duration, count)
        share = times / duration
        share = share * share * (3.0 - 2.0 * share)
        sign = self._roll_sign(robot, start, moving)
        offset = _relative(self.sense.chain.pose(start), self.sense.tool_in_world(robot))
        current = {name: float(robot[name]) for name in self.arm}
        turned = 0.0
        rows = []
        for s in share:
            config = {name: start[name] + s * (goal[name] - start[name]) for name in start}
            seed = dict(robot)
            seed.update(current)
            if sign:
                joint = moving[0]
                seed[self.roll] += sign * (config[joint] - start[joint]) - turned
                turned = sign * (config[joint] - start[joint])
            target = self.sense.world_to_base(_compose(self.sense.chain.pose(config), offset))
            current = self.sense.robot.inverse(seed, self.sense.hand.tool, target, self.arm)
            rows.append([current[name] for name in self.arm])
        return ArmTrajectory(self.arm, times, np.array(rows), (start, goal), bool(sign))


def _relative(frame: Pose, pose: Pose) -> Pose:
    """`pose` expressed in `frame` (both rotation, origin in the same frame)."""
    return frame[0].T @ pose[0], frame[0].T @ (pose[1] - frame[1])


def _compose(frame: Pose, local: Pose) -> Pose:
    """A pose given in `frame` expressed where `frame` is given."""
    return frame[0] @ local[0], frame[0] @ local[1] + frame[1]


class MotionWatch:
    """Follows one motion through the felt furniture state; `update` says when it is over and how."""

    def __init__(self, trajectory: ArmTrajectory, *, revolute: Mapping[str, bool], force_limit: float,
                 torque_limit: float, linear_tolerance: float = 1e-3, angular_tolerance: float = math.radians(0.5),
                 settle_time: float = 0.5, block_time: float = 0.02) -> None:
        start, goal = trajectory.furniture
        self.goal = goal
        self.moving = tuple(name for name in goal if goal[name] != start[name])
        self.limits = {name: torque_limit if revolute[name] else force_limit for name in goal}
        self.tolerances = {name: angular_tolerance if revolute[name] else linear_tolerance for name in goal}
        self.end = trajectory.duration
        self.settle_time = settle_time
        self.block_time = block_time
        self._over_since: float | None = None
        self._still: tuple[float, dict[str, float]] | None = None   # since when, and where, nothing has moved
        self.status = ArmStatus.MOVING
        self.message = ''

    def update(self, t: float, positions: Mapping[str, float], efforts: Mapping[str, float]) -> ArmStatus:
        """Take the felt state `t` seconds after the start; the status after it."""
        if self.status is not ArmStatus.MOVING:
            return self.status
        over = [name for name in self.moving if abs(efforts.get(name, 0.0)) > self.limits[name]]
        if over:
            self._over_since = t if self._over_since is None else self._over_since
            if t - self._over_since >= self.block_time:
                name = over[0]
                return self._finish(ArmStatus.BLOCKED, f'{name} is blocked at {positions[name]:.4g} (target '
                                    f'{self.goal[name]:.4g}): effort {efforts[name]:.3g} beyond the limit '
                                    f'{self.limits[name]:.3g}')
        else:
            self._over_since = None
        if self._still is None or any(abs(positions[name] - self._still[1][name]) > self.tolerances[name]
                                      for name in self.goal):
            self._still = (t, dict(positions))
        if t < self.end:
            return self.status
        off = [name for name in self.goal if abs(positions[name] - self.goal[name]) > self.tolerances[name]]
        if not off:
            return self._finish(ArmStatus.REACHED, '')
        # short of the goal after the planned end: over once nothing has moved for the settle time (the
        # arm may have started late: a trajectory still running keeps the joints moving)
        if t >= self.end + self.settle_time and t - self._still[0] >= self.settle_time:
            name = off[0]
            status = ArmStatus.BLOCKED if name in self.moving else ArmStatus.TIMED_OUT
            return self._finish(status, f'{name} stopped at {positions[name]:.4g}, not within '
                                f'{self.tolerances[name]:.3g} of its target {self.goal[name]:.4g}')
        return self.status

    def _finish(self, status: ArmStatus, message: str) -> ArmStatus:
        self.status, self.message = status, message
        return status
