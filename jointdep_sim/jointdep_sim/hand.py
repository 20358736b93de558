"""The PR2 gripper (pybullet_data's pr2_gripper.urdf) that grasps a furniture part and feels it at the wrist.

The gripper's base link is the wrist frame `r_wrist_roll_link` (the gripper pole starts at the
wrist); its fingertips are `TIP` ahead of it along x. A grasp welds the gripper to the part with a
fixed constraint whose pivot is the wrist origin, so the constraint's reaction is the wrench the
part exerts on the hand, about the wrist. pybullet reports that reaction with the force in world
coordinates and the torque in the gripper's frame (checked in tests/sim); `Grasp` keeps what is
needed to turn a batch of raw readings into the wrench the hand applies, in the wrist frame.

The arm that carries the hand is not simulated link by link: its effective mass and inertia at the
hand are added to the gripper base (`ARM_MASS`, `ARM_INERTIA`), and the arm's controller pushes the
gripper with an external force or torque (see drive.py). Gravity is left out of the world: it would
only add the hand's constant weight to the wrench, which the sensor bias setting reproduces.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet
import pybullet_data
from numpy.typing import NDArray

from jointdep_core.kinematics.robot import cross

__all__ = ['ARM_INERTIA', 'ARM_MASS', 'Grasp', 'Hand', 'TIP', 'rotate_back']

TIP = (0.3, 0.0, 0.0)          # fingertips in the wrist frame [m]
ARM_MASS = 2.0                 # effective mass of arm and gripper base at the hand [kg]
ARM_INERTIA = 0.01             # effective inertia of arm and gripper base about any axis [kg m^2]
FINGER_OPENING = 0.1           # finger joint angle while grasping [rad]
_PARK = (0.0, 0.0, -10.0)      # where an idle gripper waits, far from everything [m]
_RIGID = 1e5                   # maximum force of the grasp constraint [N]: it must never slip


@dataclass(frozen=True)
class Grasp:
    """A grasped joint: the constraint, the joint's geometry and the hand's pose at the moment of grasping."""

    constraint: int
    revolute: bool
    axis: NDArray[np.float64]          # joint axis, world frame (unit)
    origin: NDArray[np.float64]        # a point on the joint axis, world frame
    rotation: NDArray[np.float64]      # wrist orientation at grasp time (wrist -> world)
    wrist: NDArray[np.float64]         # wrist origin at grasp time, world frame
    centre: NDArray[np.float64]        # centre of mass of the gripper at grasp time, world frame
    inertia: float                     # effective mass [kg] / inertia about the axis [kg m^2] driven
    force_gain: NDArray[np.float64]    # joint effort = force_gain . F_wrist + torque_gain . T_wrist
    torque_gain: NDArray[np.float64]

    def applied_wrench(self, raw: NDArray[np.float64], angle: NDArray[np.float64]) -> NDArray[np.float64]:
        """(n, 6) wrench the hand applies to the part, wrist frame, from (n, 6) raw readings.

        `angle` is the joint's rotation since the grasp (zeros for a prismatic joint).
        """
        force_world = -raw[:, :3]
        local = np.empty_like(raw)
        local[:, :3] = rotate_back(force_world, self.axis, angle) @ self.rotation
        local[:, 3:] = -raw[:, 3:]
        return local

    def effort(self, wrench: NDArray[np.float64]) -> NDArray[np.float64]:
        """The joint-space effort (torque about the axis or force along it) of (n, 6) wrist-frame wrenches."""
        return wrench[:, :3] @ self.force_gain + wrench[:, 3:] @ self.torque_gain


def rotate_back(vectors: NDArray[np.float64], axis: NDArray[np.float64],
                angle: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotate each row of `vectors` by -angle about the unit `axis` (Rodrigues, vectorised)."""
    cos = np.cos(angle)[:, None]
    sin = np.sin(angle)[:, None]
    along = (vectors @ axis)[:, None] * axis
    return vectors * cos - cross(axis, vectors) * sin + along * (1.0 - cos)


class Hand:
    """One gripper body in one physics client."""

    def __init__(self, client: int) -> None:
        self.client = client
        self.body = pybullet.loadURDF(f'{pybullet_data.getDataPath()}/pr2_gripper.urdf', _PARK,
                                      physicsClientId=client)
        pybullet.changeDynamics(self.body, -1, mass=ARM_MASS, localInertiaDiagonal=[ARM_INERTIA] * 3,
                                physicsClientId=client)
        for link in range(-1, pybullet.getNumJoints(self.body, physicsClientId=client)):
            pybullet.changeDynamics(self.body, link, linearDamping=0.0, angularDamping=0.0,
                                    physicsClientId=client)
            pybullet.setCollisionFilterGroupMask(self.body, link, 0, 0, physicsClientId=client)
        for joint in range(pybullet.getNumJoints(self.body, physicsClientId=client)):
            if pybullet.getJointInfo(self.body, joint, physicsClientId=client)[2] == pybullet.JOINT_REVOLUTE:
                pybullet.resetJointState(self.body, joint, FINGER_OPENING, physicsClientId=client)
                pybullet.setJointMotorControl2(self.body, joint, pybullet.POSITION_CONTROL, FINGER_OPENING,
                                               force=10.0, physicsClientId=client)
        self.grasp: Grasp | None = None

    def take(self, body: int, link: int, *, revolute: bool, axis_local: NDArray[np.float64],
             moving: list[tuple[int, int]]) -> Grasp:
        """Put the fingertips on the origin of `link` (on its joint axis), wrist parallel to the world, and weld.

        `moving` lists the (body, link) pairs that move with the joint (the part and what is mounted on
        it); their inertia and the hand's give the controller's plant.
        """
        self.release()
        state = pybullet.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=self.client)
        origin = np.array(state[4])
        link_rotation = _matrix(state[5])
        axis = link_rotation @ axis_local
        wrist = origin - np.array(TIP)
        pybullet.resetBasePositionAndOrientation(self.body, wrist.tolist(), (0.0, 0.0, 0.0, 1.0),
                                                 physicsClientId=self.client)
        pybullet.resetBaseVelocity(self.body, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), physicsClientId=self.client)
        in_link = pybullet.invertTransform(state[4], state[5])
        pivot, orientation = pybullet.multiplyTransforms(in_link[0], in_link[1], wrist.tolist(),
                                                         (0.0, 0.0, 0.0, 1.0))
        constraint = pybullet.createConstraint(
            self.body, -1, body, link, pybullet.JOINT_FIXED, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), pivot,
            parentFrameOrientation=(0.0, 0.0, 0.0, 1.0), childFrameOrientation=orientation,
            physicsClientId=self.client)
        pybullet.changeConstraint(constraint, maxForce=_RIGID, physicsClientId=self.client)
        rotation = np.eye(3)
        centre = np.array(pybullet.getBasePositionAndOrientation(self.body, physicsClientId=self.client)[0])
        if revolute:
            force_gain = rotation.T @ np.cross(axis, wrist - origin)
            torque_gain = rotation.T @ axis
        else:
            force_gain = rotation.T @ axis
            torque_gain = np.zeros(3)
        links = pybullet.getNumJoints(self.body, physicsClientId=self.client)
        parts = moving + [(self.body, link) for link in range(-1, links)]
        inertia = sum(_inertia(self.client, b, k, revolute, axis, origin) for b, k in parts)
        self.grasp = Grasp(constraint, revolute, axis, origin, rotation, wrist, centre, inertia,
                           force_gain, torque_gain)
        return self.grasp

    def release(self) -> None:
        """Let go of the grasped part (if any) and park the gripper at rest."""
        if self.grasp is None:
            return
        pybullet.removeConstraint(self.grasp.constraint, physicsClientId=self.client)
        pybullet.resetBasePositionAndOrientation(self.body, _PARK, (0.0, 0.0, 0.0, 1.0),
                                                 physicsClientId=self.client)
        pybullet.resetBaseVelocity(self.body, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), physicsClientId=self.client)
        self.grasp = None


def _matrix(quaternion: tuple[float, ...]) -> NDArray[np.float64]:
    """Rotation matrix of a pybullet quaternion (x, y, z, w)."""
    return np.array(pybullet.getMatrixFromQuaternion(quaternion), dtype=np.float64).reshape(3, 3)


def _inertia(client: int, body: int, link: int, revolute: bool, axis: NDArray[np.float64],
             origin: NDArray[np.float64]) -> float:
    """Mass (prismatic) or moment of inertia about the axis through `origin` (revolute) of one link."""
    info = pybullet.getDynamicsInfo(body, link, physicsClientId=client)
    mass = float(info[0])
    if not revolute:
        return mass
    if link == -1:
        centre, orientation = pybullet.getBasePositionAndOrientation(body, physicsClientId=client)
    else:
        centre, orientation = pybullet.getLinkState(body, link, computeForwardKinematics=True,
                                                    physicsClientId=client)[:2]
    rotation = _matrix(orientation)
    local_axis = rotation.T @ axis
    offset = np.array(centre) - origin
    radial = offset - (offset @ axis) * axis
    return float(local_axis @ (np.array(info[2]) * local_axis) + mass * (radial @ radial))
