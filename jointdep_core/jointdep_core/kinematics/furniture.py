"""The furniture's kinematics (Pinocchio) from a world file: the chain of joints that carries the grasped part.

The chain runs from the furniture's fixed body through every `parent` to the grasped joint (for
pr2_cabinet: drawer, then key). Link frames are parallel to the world at the lower limits, as in
the world file; a joint's Pinocchio variable is its position minus its lower limit. The grasp frame
sits on the grasped joint's part: its x axis is the approach, z the grasp's `up`, y = z x x.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from jointdep_core.kinematics._backend import pinocchio
from jointdep_core.kinematics.errors import KinematicsError
from jointdep_core.kinematics.robot import Pose
from jointdep_core.world_types import Grasp, World

__all__ = ['FurnitureChain', 'grasp_rotation']

_SOLVE_TOLERANCE = 1e-10   # Gauss-Newton stops when the step is this small [m | rad]


def grasp_rotation(grasp: Grasp) -> NDArray[np.float64]:
    """The gripper's orientation in the world at the lower limits: columns approach, up x approach, up."""
    x = np.array(grasp.approach, dtype=np.float64)
    z = np.array(grasp.up, dtype=np.float64)
    return np.column_stack([x, np.cross(z, x), z])


class FurnitureChain:
    """Pose of the grasp frame as a function of the chain's joint positions, and the inverse."""

    def __init__(self, world: World) -> None:
        pin = pinocchio()
        if world.grasp is None:
            raise KinematicsError(f'{world.name}: the world file has no grasp entry (which part the robot holds)')
        grasp = world.grasp
        chain = [grasp.joint]
        while (parent := world.joint(chain[-1]).parent) is not None:
            chain.append(parent)
        self.world = world
        self.grasp = grasp
        self.names: tuple[str, ...] = tuple(reversed(chain))
        self.revolute = tuple(world.joint(name).type == 'revolute' for name in self.names)
        self._lower = np.array([world.joint(name).lower for name in self.names])
        self._upper = np.array([world.joint(name).upper for name in self.names])
        model = pin.Model()
        parent_id, parent_place = 0, np.zeros(3)
        for name in self.names:
            joint = world.joint(name)
            axis = np.array(joint.axis, dtype=np.float64)
            kind = pin.JointModelRevoluteUnaligned(axis) if joint.type == 'revolute' else \
                pin.JointModelPrismaticUnaligned(axis)
            place = np.array(joint.position, dtype=np.float64)
            parent_id = model.addJoint(parent_id, kind, pin.SE3(np.eye(3), place - parent_place), name)
            model.appendBodyToJoint(parent_id, pin.Inertia.Zero(), pin.SE3.Identity())
            parent_place = place
        placement = pin.SE3(grasp_rotation(grasp), np.array(grasp.position) - parent_place)
        self._frame = model.addFrame(pin.Frame('grasp', parent_id, placement, pin.FrameType.OP_FRAME))
        self._model = model
        self._data = model.createData()

    def _q(self, positions: Mapping[str, float]) -> NDArray[np.float64]:
        """Pinocchio's variables (offset by the lower limits); unnamed chain joints at their lower limit."""
        return np.array([positions.get(name, lower) for name, lower in zip(self.names, self._lower)]) - self._lower

    def pose(self, positions: Mapping[str, float]) -> Pose:
        """The grasp frame in the world at the chain positions (missing joints at their lower limit)."""
        pin = pinocchio()
        pin.framesForwardKinematics(self._model, self._data, self._q(positions))
        placement = self._data.oMf[self._frame]
        return np.array(placement.rotation), np.array(placement.translation)

    def jacobian(self, positions: Mapping[str, float]) -> NDArray[np.float64]:
        """(6, n) Jacobian of the grasp frame, world-aligned axes at the frame's origin (linear rows first)."""
        pin = pinocchio()
        q = self._q(positions)
        pin.framesForwardKinematics(self._model, self._data, q)
        return np.array(pin.computeFrameJacobian(self._model, self._data, q, self._frame,
                                                 pin.ReferenceFrame.LOCAL_WORLD_ALIGNED))

    def solve(self, pose: Pose, guess: Mapping[str, float] | None = None, *,
              iterations: int = 20) -> tuple[dict[str, float], float]:
        """Chain positions whose grasp frame is nearest `pose` (Gauss-Newton on log6), and the residual |log6|."""
        pin = pinocchio()
        target = pin.SE3(np.asarray(pose[0], dtype=np.float64), np.asarray(pose[1], dtype=np.float64))
        q = self._q(guess or {})
        for _ in range(iterations):
            pin.framesForwardKinematics(self._model, self._data, q)
            error = np.asarray(pin.log6(self._data.oMf[self._frame].actInv(target)).vector)
            jacobian = np.asarray(pin.computeFrameJacobian(self._model, self._data, q, self._frame,
                                                           pin.ReferenceFrame.LOCAL))
            step = np.linalg.lstsq(jacobian, error, rcond=None)[0]
            q = q + step
            if float(np.abs(step).max()) < _SOLVE_TOLERANCE:
                break
        pin.framesForwardKinematics(self._model, self._data, q)
        residual = float(np.linalg.norm(pin.log6(self._data.oMf[self._frame].actInv(target)).vector))
        values = q + self._lower
        return {name: float(value) for name, value in zip(self.names, values)}, residual

    def efforts(self, positions: Mapping[str, float], force: NDArray[np.float64],
                torque: NDArray[np.float64]) -> dict[str, float]:
        """Generalised force on each chain joint [N | N m] of a wrench the hand applies at the grasp frame.

        `force` and `torque` in world axes, the torque about the grasp frame's origin: a torque
        about a revolute joint's axis, a force along a prismatic joint's axis (J^T w).
        """
        wrench = np.concatenate([np.asarray(force, dtype=np.float64), np.asarray(torque, dtype=np.float64)])
        values = self.jacobian(positions).T @ wrench
        return {name: float(value) for name, value in zip(self.names, values)}

    def limits(self, name: str) -> tuple[float, float]:
        """Lower and upper limit of a chain joint."""
        if name not in self.names:
            raise KinematicsError(f'{self.world.name}: {name!r} does not carry the grasped part; the gripper '
                                  f'holding {self.grasp.joint} can move {", ".join(self.names)}')
        index = self.names.index(name)
        return float(self._lower[index]), float(self._upper[index])
