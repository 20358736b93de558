"""A robot's kinematics from its URDF text (Pinocchio): frame poses, the hand's weight, inverse kinematics of an arm.

Positions are given and returned by joint name, as on /joint_states (continuous joints as angles;
Pinocchio stores them as cos/sin pairs internally). Joints the caller does not name keep their
neutral position. Poses are (rotation 3x3, translation 3) in the model's root frame, the robot's
base (base_footprint on a PR2), z up.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
import numpy as np
from numpy.typing import NDArray

from jointdep_core.kinematics._backend import pinocchio
from jointdep_core.kinematics.errors import KinematicsError

__all__ = ['Pose', 'RobotModel', 'cross']

Pose = tuple[NDArray[np.float64], NDArray[np.float64]]   # rotation (3, 3), translation (3,)

_IK_DAMPING = 1e-4       # damped least squares: lambda^2
_IK_TOLERANCE = 1e-10    # |log6| at which the iterations stop
_IK_ACCEPT = 1e-5        # |log6| a solution may keep at the end (10 um / 10 urad)


def cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cross product of 3-vectors or of the rows of (n, 3) arrays, broadcast as numpy's.

    numpy 2's np.cross costs about 150 us a call here (axis handling, error state), more than the
    forward kinematics it serves on every joint state and every tick of the simulated F/T sensor.
    """
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1], a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


@dataclass(frozen=True)
class _Joint:
    """Where one named joint lives in Pinocchio's configuration and velocity vectors."""

    name: str
    index: int
    idx_q: int
    idx_v: int
    continuous: bool


class RobotModel:
    """Kinematics of a robot description (URDF XML text); mesh files are never read."""

    def __init__(self, urdf: str) -> None:
        pin = pinocchio()
        try:
            self._model = pin.buildModelFromXML(urdf)
        except (RuntimeError, ValueError) as exc:
            raise KinematicsError(f'robot_description: not a URDF Pinocchio can read: {exc}') from exc
        self._data = self._model.createData()
        self._last: tuple[tuple[tuple[str, float], ...], NDArray[np.float64]] | None = None   # configuration memo
        self._joints: dict[str, _Joint] = {}
        for index in range(1, self._model.njoints):
            joint = self._model.joints[index]
            if joint.nv != 1:
                continue
            self._joints[self._model.names[index]] = _Joint(self._model.names[index], index, joint.idx_q,
                                                            joint.idx_v, joint.nq == 2)

    @property
    def name(self) -> str:
        """The robot's name in the URDF."""
        return str(self._model.name)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The movable one-degree-of-freedom joints, in the model's order."""
        return tuple(self._joints)

    def has_frame(self, frame: str) -> bool:
        """Whether the URDF has a link (or joint) called `frame`."""
        return bool(self._model.existFrame(frame))

    def _frame(self, frame: str) -> int:
        if not self._model.existFrame(frame):
            raise KinematicsError(f'{self.name}: no link or frame {frame!r} in the robot description')
        return int(self._model.getFrameId(frame))

    def supporting(self, frame: str) -> tuple[str, ...]:
        """The movable joints between the root and `frame`, root first: those that move it."""
        parent = self._model.frames[self._frame(frame)].parentJoint
        return tuple(name for name in (self._model.names[j] for j in self._model.supports[parent])
                     if name in self._joints)

    def _joint(self, name: str) -> _Joint:
        joint = self._joints.get(name)
        if joint is None:
            raise KinematicsError(f'{self.name}: no movable joint {name!r} in the robot description')
        return joint

    def configuration(self, positions: Mapping[str, float]) -> NDArray[np.float64]:
        """Pinocchio's configuration vector for joint positions by name (unknown names are ignored).

        The last one is remembered: one joint state is asked for several frames and the hand's mass.
        """
        key = tuple(positions.items())
        if self._last is not None and self._last[0] == key:
            return self._last[1].copy()
        q = pinocchio().neutral(self._model)
        for name, value in positions.items():
            joint = self._joints.get(name)
            if joint is None:
                continue
            if joint.continuous:
                q[joint.idx_q], q[joint.idx_q + 1] = math.cos(value), math.sin(value)
            else:
                q[joint.idx_q] = value
        q = np.asarray(q, dtype=np.float64)
        self._last = key, q.copy()
        return q

    def positions(self, q: NDArray[np.float64], names: Sequence[str],
                  near: Mapping[str, float] | None = None) -> dict[str, float]:
        """Joint positions by name from a configuration vector; continuous joints unwrapped next to `near`."""
        result = {}
        for name in names:
            joint = self._joint(name)
            if joint.continuous:
                angle = math.atan2(q[joint.idx_q + 1], q[joint.idx_q])
                if near is not None and name in near:
                    angle += 2.0 * math.pi * round((near[name] - angle) / (2.0 * math.pi))
                result[name] = angle
            else:
                result[name] = float(q[joint.idx_q])
        return result

    def pose(self, positions: Mapping[str, float], frame: str) -> Pose:
        """Pose of `frame` in the root frame at the given joint positions."""
        return self.poses(positions, (frame,))[0]

    def poses(self, positions: Mapping[str, float], frames: Sequence[str]) -> list[Pose]:
        """Poses of several frames in the root frame at the same joint positions (one forward kinematics pass)."""
        pin = pinocchio()
        frame_ids = [self._frame(frame) for frame in frames]
        pin.forwardKinematics(self._model, self._data, self.configuration(positions))
        result = []
        for frame_id in frame_ids:
            placement = pin.updateFramePlacement(self._model, self._data, frame_id)
            result.append((np.array(placement.rotation), np.array(placement.translation)))
        return result

    def relative(self, positions: Mapping[str, float], frame: str, base: str) -> Pose:
        """Pose of `frame` in `base`."""
        rotation_b, origin_b = self.pose(positions, base)
        rotation_f, origin_f = self.pose(positions, frame)
        return rotation_b.T @ rotation_f, rotation_b.T @ (origin_f - origin_b)

    def subtree_mass(self, positions: Mapping[str, float], joint: str) -> tuple[float, NDArray[np.float64]]:
        """Mass [kg] and centre of mass (root frame) of everything `joint` carries (the links beyond it)."""
        pin = pinocchio()
        index = self._joint(joint).index
        pin.centerOfMass(self._model, self._data, self.configuration(positions), True)
        # the subtree's centre of mass comes in the joint's own frame
        return float(self._data.mass[index]), np.array(self._data.oMi[index].act(self._data.com[index]))

    @property
    def gravity(self) -> NDArray[np.float64]:
        """Gravity in the root frame [m/s^2]."""
        return np.array(self._model.gravity.linear)

    def inverse(self, positions: Mapping[str, float], frame: str, target: Pose, joints: Sequence[str], *,
                iterations: int = 300) -> dict[str, float]:
        """Positions of `joints` that put `frame` at `target`, starting from `positions` (damped least squares).

        Joints outside `joints` stay where `positions` has them. Raises KinematicsError when the
        pose is not reached within `iterations` (out of reach, or a joint limit in the way).
        """
        pin = pinocchio()
        frame_id = self._frame(frame)
        chosen = [self._joint(name) for name in joints]
        columns = [joint.idx_v for joint in chosen]
        goal = pin.SE3(np.asarray(target[0], dtype=np.float64), np.asarray(target[1], dtype=np.float64))
        q = self.configuration(positions)
        lower, upper = self._model.lowerPositionLimit, self._model.upperPositionLimit
        error = np.full(6, np.inf)
        for _ in range(iterations):
            pin.framesForwardKinematics(self._model, self._data, q)
            error = np.asarray(pin.log6(self._data.oMf[frame_id].actInv(goal)).vector)
            if float(np.linalg.norm(error)) < _IK_TOLERANCE:
                break
            jacobian = pin.computeFrameJacobian(self._model, self._data, q, frame_id, pin.ReferenceFrame.LOCAL)
            jacobian = np.asarray(jacobian)[:, columns]
            step = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + _IK_DAMPING * np.eye(6), error)
            velocity = np.zeros(self._model.nv)
            velocity[columns] = step
            q = pin.integrate(self._model, q, velocity)
            for joint in chosen:
                if not joint.continuous:
                    q[joint.idx_q] = min(max(q[joint.idx_q], lower[joint.idx_q]), upper[joint.idx_q])
        pin.framesForwardKinematics(self._model, self._data, q)
        error = np.asarray(pin.log6(self._data.oMf[frame_id].actInv(goal)).vector)
        if float(np.linalg.norm(error)) > _IK_ACCEPT:
            raise KinematicsError(f'{self.name}: {frame} cannot reach the pose (residual '
                                  f'{float(np.linalg.norm(error)):.3g} after {iterations} iterations)')
        return self.positions(q, joints, near=positions)

    def limits(self, joint: str) -> tuple[float, float]:
        """Position limits of a joint (-inf, inf for a continuous one)."""
        info = self._joint(joint)
        if info.continuous:
            return -math.inf, math.inf
        return float(self._model.lowerPositionLimit[info.idx_q]), float(self._model.upperPositionLimit[info.idx_q])

    def __repr__(self) -> str:
        """Name and size."""
        return f'RobotModel({self.name!r}, {len(self._joints)} joints)'
