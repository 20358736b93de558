"""Furniture joint states from the robot's own joints, and the wrist wrench projected onto the held joints.

The robot's gripper holds the part of the world's grasp joint. At calibration the furniture is at a
known configuration (by default every joint at its lower limit, where the world file places the
grasp): the tool frame's pose from the robot's forward kinematics and the grasp frame's pose from the
furniture's then place the furniture in the robot's base frame. Afterwards every robot joint state
gives the tool frame's pose, and the furniture chain's positions are the ones whose grasp frame
lies there (FurnitureChain.solve).

The wrist sensor measures the wrench the arm applies to the hand, at the sensor frame's origin in its
axes: the wrench the hand applies to the part plus the support of the hand's own weight. The weight
(mass and centre of mass of everything beyond the sensor joint, from the URDF) is taken out, the
rest is moved to the grasp frame and mapped onto the chain's joints through the furniture's Jacobian.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from jointdep_core.kinematics.errors import KinematicsError
from jointdep_core.kinematics.furniture import FurnitureChain
from jointdep_core.kinematics.robot import Pose, RobotModel, cross

__all__ = ['HandFrames', 'LIMIT_TOLERANCE', 'PR2_RIGHT_HAND', 'Proprioception', 'WrenchProjector']

# How far beyond its URDF limits [rad | m] a joint that carries the hand may be reported and still be
# felt: encoders and simulators overshoot a little; further out the state is corrupt.
LIMIT_TOLERANCE = 0.05


@dataclass(frozen=True)
class HandFrames:
    """Which frames of the robot description are the tool, the F/T sensor and the joint the hand hangs on."""

    tool: str
    sensor: str
    hand_joint: str


PR2_RIGHT_HAND = HandFrames(tool='r_gripper_tool_frame', sensor='r_wrist_roll_link', hand_joint='r_wrist_roll_joint')


@dataclass(frozen=True)
class WrenchProjector:
    """Maps batches of sensor wrenches to chain efforts at one robot configuration (vectorised)."""

    names: tuple[str, ...]
    rotation: NDArray[np.float64]        # sensor -> world axes
    lever: NDArray[np.float64]           # sensor origin minus grasp origin, world axes
    weight_force: NDArray[np.float64]    # the hand's weight support in sensor axes [N]
    weight_torque: NDArray[np.float64]   # and its moment about the sensor origin [N m]
    jacobian: NDArray[np.float64]        # (6, n) furniture Jacobian at the grasp frame, world-aligned

    def hand_wrench(self, force: NDArray[np.float64],
                    torque: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(n, 3) force and torque the hand applies at the grasp frame, world axes, from (n, 3) sensor readings."""
        force_w = (np.atleast_2d(force) - self.weight_force) @ self.rotation.T
        torque_w = (np.atleast_2d(torque) - self.weight_torque) @ self.rotation.T
        return force_w, torque_w + cross(self.lever, force_w)

    def efforts(self, force: NDArray[np.float64], torque: NDArray[np.float64]) -> NDArray[np.float64]:
        """(n, joints) generalised forces on the chain joints of (n, 3) sensor forces and torques."""
        force_w, torque_w = self.hand_wrench(force, torque)
        return np.hstack([force_w, torque_w]) @ self.jacobian


class Proprioception:
    """The furniture as the robot feels it through the grasp: positions from FK, efforts from the wrist wrench."""

    def __init__(self, robot: RobotModel, chain: FurnitureChain, hand: HandFrames = PR2_RIGHT_HAND) -> None:
        for frame in (hand.tool, hand.sensor):
            if not robot.has_frame(frame):
                raise KinematicsError(f'{robot.name}: the robot description has no frame {frame!r}')
        if hand.hand_joint not in robot.joint_names:
            raise KinematicsError(f'{robot.name}: the robot description has no movable joint {hand.hand_joint!r}')
        self.robot = robot
        self.chain = chain
        self.hand = hand
        # a robot joint state without one of these cannot place the tool or the sensor
        self.required = tuple(dict.fromkeys(robot.supporting(hand.tool) + robot.supporting(hand.sensor)))
        self._limits = {name: robot.limits(name) for name in self.required}
        self._world_base: Pose | None = None
        self._last: dict[str, float] = {}

    @property
    def names(self) -> tuple[str, ...]:
        """The furniture joints the grasp lets the robot feel (the chain carrying the grasped part)."""
        return self.chain.names

    @property
    def calibrated(self) -> bool:
        """Whether `calibrate` has placed the furniture."""
        return self._world_base is not None

    @property
    def world_in_base(self) -> Pose:
        """The furniture's world frame in the robot's base frame."""
        rotation, origin = self._placement()
        return rotation.T, -rotation.T @ origin

    def _placement(self) -> Pose:
        if self._world_base is None:
            raise KinematicsError('proprioception: not calibrated yet (no robot joint state seen)')
        return self._world_base

    def require(self, robot_positions: Mapping[str, float]) -> None:
        """KinematicsError unless the positions name every joint that moves the tool or the sensor (the model
        would put a joint left out at zero, and the furniture would seem to move), each within its limits
        (give or take LIMIT_TOLERANCE; taken as reported, not clipped, since the hand is where they put it)."""
        missing = [name for name in self.required if name not in robot_positions]
        if missing:
            raise KinematicsError(f'{len(missing)} of the joints that carry {self.hand.tool} and {self.hand.sensor} '
                                  f'have no position ({", ".join(missing)})')
        for name, (lower, upper) in self._limits.items():
            value = robot_positions[name]
            if not lower - LIMIT_TOLERANCE <= value <= upper + LIMIT_TOLERANCE:
                raise KinematicsError(f'{name} is at {value:.6g}, outside its limits [{lower:g}, {upper:g}] '
                                      f'by more than {LIMIT_TOLERANCE:g}')

    def calibrate(self, robot_positions: Mapping[str, float], furniture: Mapping[str, float] | None = None) -> None:
        """Register the furniture: it is at `furniture` (default: lower limits) with the robot at `robot_positions`."""
        self.require(robot_positions)
        start = dict(furniture or {})
        rotation_g, origin_g = self.chain.pose(start)
        rotation_t, origin_t = self.robot.pose(robot_positions, self.hand.tool)
        rotation = rotation_g @ rotation_t.T
        self._world_base = rotation, origin_g - rotation @ origin_t
        self._last = {name: start.get(name, self.chain.limits(name)[0]) for name in self.chain.names}

    def tool_in_world(self, robot_positions: Mapping[str, float]) -> Pose:
        """The tool frame's pose in the furniture's world frame."""
        return self._in_world(self.robot.pose(robot_positions, self.hand.tool))

    def _in_world(self, pose: Pose) -> Pose:
        """A pose in the robot's base frame expressed in the furniture's world frame."""
        rotation_wb, origin_wb = self._placement()
        return rotation_wb @ pose[0], rotation_wb @ pose[1] + origin_wb

    def world_to_base(self, pose: Pose) -> Pose:
        """A pose in the furniture's world frame expressed in the robot's base frame."""
        rotation_wb, origin_wb = self._placement()
        return rotation_wb.T @ pose[0], rotation_wb.T @ (pose[1] - origin_wb)

    def positions(self, robot_positions: Mapping[str, float],
                  near: Mapping[str, float] | None = None) -> tuple[dict[str, float], float]:
        """Chain joint positions [m | rad] felt at the robot's joint positions, and the fit residual |log6|.

        The solve starts from `near` when given (positions known to be close), else from the last ones solved.
        """
        return self._solve(self.tool_in_world(robot_positions), near)

    def _solve(self, tool: Pose, near: Mapping[str, float] | None = None) -> tuple[dict[str, float], float]:
        """Chain positions whose grasp frame is at the tool's pose (world frame), from `near` or the last ones."""
        positions, residual = self.chain.solve(tool, self._last if near is None else near)
        self._last = positions
        return positions, residual

    def projector(self, robot_positions: Mapping[str, float],
                  furniture: Mapping[str, float] | None = None) -> WrenchProjector:
        """Everything needed to project sensor wrenches at this robot (and furniture) configuration."""
        tool, sensor = self.robot.poses(robot_positions, (self.hand.tool, self.hand.sensor))
        return self._projector(robot_positions, self._in_world(tool), sensor, furniture)

    def feel(self, robot_positions: Mapping[str, float]) -> tuple[dict[str, float], float, WrenchProjector]:
        """`positions` and `projector` of one robot joint state, with one forward kinematics pass for both."""
        self.require(robot_positions)
        tool, sensor = self.robot.poses(robot_positions, (self.hand.tool, self.hand.sensor))
        tool_w = self._in_world(tool)
        positions, residual = self._solve(tool_w)
        return positions, residual, self._projector(robot_positions, tool_w, sensor, positions)

    def _projector(self, robot_positions: Mapping[str, float], tool: Pose, sensor: Pose,
                   furniture: Mapping[str, float] | None) -> WrenchProjector:
        """The projector from the tool's pose (world frame) and the sensor's (base frame) at `robot_positions`."""
        rotation_wb, origin_wb = self._placement()
        rotation_s, origin_s = sensor
        mass, centre = self.robot.subtree_mass(robot_positions, self.hand.hand_joint)
        support = -mass * self.robot.gravity                      # base axes: what holds the hand up
        weight_force = rotation_s.T @ support
        weight_torque = rotation_s.T @ cross(centre - origin_s, support)
        jacobian = self.chain.jacobian(furniture if furniture is not None else self._last)
        return WrenchProjector(self.chain.names, rotation_wb @ rotation_s, rotation_wb @ origin_s + origin_wb - tool[1],
                               weight_force, weight_torque, jacobian)

    def efforts(self, robot_positions: Mapping[str, float], force: NDArray[np.float64],
                torque: NDArray[np.float64]) -> dict[str, float]:
        """Effort on each chain joint of one sensor reading (force [N], torque [N m] in the sensor frame)."""
        values = self.projector(robot_positions).efforts(np.asarray(force), np.asarray(torque))[0]
        return {name: float(value) for name, value in zip(self.chain.names, values)}
