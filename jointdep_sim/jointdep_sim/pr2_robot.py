"""The whole PR2 beside a world's furniture (pybullet, DIRECT), its right gripper holding the world's grasp point.

Robot: example-robot-data's pr2.urdf (see pr2_description.py), turned for pybullet at load time: its
package:// URIs into file paths, collision shapes dropped (nothing in the scene touches anything: the
gripper holds the part by a constraint) and every joint but the seven of the right arm frozen at a
fixed value (baked into the joint's origin, so pybullet merges the fixed links and steps a 7-joint
arm). The frozen joints' values (torso height, a tucked left arm, the rest zero) are published with
the arm's, so a joint state carries every movable joint of the real URDF.

Placement: the base stands on the floor facing the grasp's approach direction, the right shoulder
`SHOULDER_BACK` behind the tool point, the torso lifted to put the shoulder `SHOULDER_ABOVE` above
it; the arm's start configuration puts the tool frame (r_gripper_tool_frame) on the grasp frame
(pybullet inverse kinematics), where a fixed constraint welds the hand to the part.

Arm: a joint-space PID per joint (gains from the arm's mass matrix at the start, a triple pole at
`bandwidth`, torques clipped to the URDF's effort limits) follows the latest joint trajectory
(linear interpolation between waypoints), like ros2_control's joint trajectory controller on
effort interfaces; a new trajectory replaces the old one, an empty one holds the arm where it is.
Path tolerances, as the controller's `constraints.<joint>.trajectory`: while a trajectory runs, a
joint whose tracking error exceeds its `path_tolerance` aborts it in that physics step and the arm
is held where it is (`aborts` lists them). `PATH_TOLERANCE`: 2 mrad for the six joints that carry a
pull (a free motion tracks within 0.6 mrad at the default speeds, 1.9 mrad at 0.5 m/s; pulling a
locked drawer they pass 2 mrad at about 100 N, where the error grows 60 mrad/s), 20 mrad for the
wrist roll (5 mrad turning the key through its 0.3 N m feedback band at 1.5 rad/s, 8 mrad at 4 rad/s).
The integral term is clamped per joint to the real PR2's `i_clamp` (`INTEGRAL_CLAMP`, the gains of
its r_arm_controller): against a locked joint the hold's reference and the lock's differ by the
push's deflection, and an unclamped integral would wind up to the effort limits (hundreds of N on
the welded grasp) while the arm holds.
Gravity is off: the PR2's arm is spring-counterbalanced (its gazebo model turns gravity off for the
arm links) and the furniture's joints are horizontal or balanced.

Furniture: as in simulation.py, a free joint resists with its friction (a velocity motor at target
0), a locked joint is held by a position motor; both are updated whenever a joint crosses a
feedback or free-range end.

Wrist F/T (what a PR2 reports on ft/r_gripper_motor): the wrench the arm applies to the hand at the
origin of r_wrist_roll_link, in its axes: the grasp constraint's reaction (the wrench the hand
applies to the part) moved from the tool point to the wrist, plus the support of the hand's weight
(its mass and centre of mass as pybullet has them, in a gravity of 9.81 m/s^2), plus noise and bias.
"""

from __future__ import annotations

import math
import os
import tempfile
import weakref
import xml.etree.ElementTree as ET
from bisect import bisect_left, bisect_right
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pybullet
from jointdep_core.kinematics.robot import cross
from jointdep_core.world_types import Grasp, World
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from jointdep_sim.errors import SimulationError
from jointdep_sim.pr2_description import resolve_packages, robot_description
from jointdep_sim.pr2_parameters import ARM_JOINTS, PATH_TOLERANCE
from jointdep_sim.simulation import WrenchSamples
from jointdep_sim.urdf import piece_urdf, pieces

__all__ = ['ARM_JOINTS', 'FROZEN', 'GRAVITY', 'INTEGRAL_CLAMP', 'PATH_TOLERANCE', 'SHOULDER_ABOVE', 'SHOULDER_BACK',
           'PathAbort', 'Pr2World']

WRIST_LINK = 'r_wrist_roll_link'
TOOL_OFFSET = (0.18, 0.0, 0.0)     # r_gripper_tool_frame in r_wrist_roll_link (r_gripper_palm + tool joints)
SHOULDER_BACK = 0.9                # horizontal distance of the right shoulder behind the tool point [m]
SHOULDER_ABOVE = 0.2               # height of the shoulder above the tool point [m]
# where the arm's inverse kinematics starts: elbow out to the right, so that the drawer's whole
# travel stays inside the wrist flex and elbow limits
ARM_SEED = (0.0, 0.3, -1.57, -1.5, 1.57, -0.3, 0.0)
GRAVITY = 9.81                     # for the hand's weight in the F/T reading [m/s^2]
# most torque the integral term may give per arm joint [N m]: the i_clamp of the PR2's r_arm_controller
# (pr2_controller_configuration's JointTrajectoryActionController gains)
INTEGRAL_CLAMP = (4.0, 4.0, 4.0, 4.0, 2.0, 2.0, 2.0)
# Joints other than the right arm's, frozen at these positions (all others at 0); the torso is placed per world.
FROZEN = {'l_shoulder_pan_joint': 1.5, 'l_shoulder_lift_joint': 1.2, 'l_elbow_flex_joint': -2.0,
          'l_wrist_flex_joint': -0.5, 'r_gripper_l_finger_joint': 0.05, 'r_gripper_r_finger_joint': 0.05,
          'r_gripper_l_finger_tip_joint': 0.05, 'r_gripper_r_finger_tip_joint': 0.05}
_SHOULDER = (-0.05, -0.188, 0.051 + 0.739675)   # right shoulder pan joint in base_footprint, torso at 0 [m]
_RIGID = 1e5                       # maximum force of the grasp constraint [N]


@dataclass(frozen=True)
class PathAbort:
    """A trajectory the arm's controller aborted: when and how long after it began [s], which joint, its tracking
    error and tolerance [rad] (an abort right at the start is a trajectory planned from elsewhere than the arm)."""

    t: float
    joint: str
    error: float
    tolerance: float
    into: float


@dataclass(frozen=True)
class _Prepared:
    """The URDF text pybullet loads and what was frozen in it."""

    text: str
    movable: tuple[str, ...]          # every non-fixed joint of the original URDF, file order
    frozen: dict[str, float]
    efforts: dict[str, float]         # effort limits of the arm joints [N m]


def prepare_urdf(original: str, frozen: Mapping[str, float], keep: Sequence[str]) -> _Prepared:
    """URDF text for pybullet: joints not in `keep` fixed at their `frozen` value (default 0), no collisions."""
    root = ET.fromstring(original)
    movable: list[str] = []
    values: dict[str, float] = {}
    efforts: dict[str, float] = {}
    for element in root.findall('joint'):
        name, kind = element.get('name', ''), element.get('type', 'fixed')
        if kind in ('fixed', 'floating', 'planar'):
            continue
        movable.append(name)
        limit = element.find('limit')
        if name in keep:
            efforts[name] = float(limit.get('effort', 'inf')) if limit is not None else math.inf
            continue
        value = float(frozen.get(name, 0.0))
        if limit is not None and kind != 'continuous':
            value = min(max(value, float(limit.get('lower', value))), float(limit.get('upper', value)))
        values[name] = value
        _bake(element, kind, value)
        element.set('type', 'fixed')
    for link in root.findall('link'):
        for collision in link.findall('collision'):
            link.remove(collision)
        if link.find('inertial') is None:      # a bare frame: massless, as in the URDF (pybullet would make it 1 kg)
            inertial = ET.SubElement(link, 'inertial')
            ET.SubElement(inertial, 'mass', value='0')
            ET.SubElement(inertial, 'inertia', ixx='0', iyy='0', izz='0', ixy='0', ixz='0', iyz='0')
    for extra in root.findall('gazebo') + root.findall('transmission'):
        root.remove(extra)
    return _Prepared(resolve_packages(ET.tostring(root, encoding='unicode')), tuple(movable), values, efforts)


def _bake(element: ET.Element, kind: str, value: float) -> None:
    """Fold a joint's position into its origin, so that the joint can be fixed there."""
    origin = element.find('origin')
    if origin is None:
        origin = ET.SubElement(element, 'origin')
    xyz = np.array([float(v) for v in origin.get('xyz', '0 0 0').split()])
    rotation = Rotation.from_euler('xyz', [float(v) for v in origin.get('rpy', '0 0 0').split()])
    axis_element = element.find('axis')
    axis = np.array([float(v) for v in (axis_element.get('xyz', '1 0 0') if axis_element is not None
                                        else '1 0 0').split()])
    axis = axis / np.linalg.norm(axis)
    if kind == 'prismatic':
        xyz = xyz + rotation.apply(axis * value)
    else:
        rotation = rotation * Rotation.from_rotvec(axis * value)
    origin.set('xyz', ' '.join(repr(float(v)) for v in xyz))
    origin.set('rpy', ' '.join(repr(float(v)) for v in rotation.as_euler('xyz')))


def base_pose(grasp: Grasp) -> tuple[tuple[float, float, float], tuple[float, float, float, float], float]:
    """Where the robot stands for a grasp: base position, orientation (quaternion x y z w) and torso height."""
    approach = np.array(grasp.approach)
    yaw = math.atan2(approach[1], approach[0])
    if math.hypot(approach[0], approach[1]) < 1e-6:
        raise SimulationError('robot pr2: a grasp approaching vertically is out of the arm\'s reach')
    tool = np.array(grasp.position)
    torso = min(max(tool[2] + SHOULDER_ABOVE - _SHOULDER[2], 0.0), 0.31)
    heading = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    shoulder = tool - SHOULDER_BACK * heading
    offset = Rotation.from_euler('z', yaw).apply([_SHOULDER[0], _SHOULDER[1], 0.0])
    base = shoulder - offset
    quaternion = Rotation.from_euler('z', yaw).as_quat()
    return (float(base[0]), float(base[1]), 0.0), tuple(float(v) for v in quaternion), float(torso)  # type: ignore[return-value]


class Pr2World:
    """The PR2 holding the furniture of a world with a grasp entry; step, follow trajectories, read what it feels.

    Settings (keyword-only, SI): `time_step` [s]; F/T noise standard deviations `force_noise` [N] and
    `torque_noise` [N m] and biases; `bandwidth` of the arm's joint controller [rad/s]; `lock_force`
    [N | N m]; `solver_iterations` of pybullet's constraint solver; `configuration`: start positions
    of some furniture joints (others at their lower limit; the grasp is made there); `path_tolerance`
    per arm joint [rad] (those not named: `PATH_TOLERANCE`); `on_abort` is called with every
    trajectory the controller aborts.
    """

    def __init__(self, world: World, *, seed: int = 0, time_step: float = 1e-3, force_noise: float = 0.05,
                 torque_noise: float = 0.002, force_bias: Iterable[float] = (0.0, 0.0, 0.0),
                 torque_bias: Iterable[float] = (0.0, 0.0, 0.0), bandwidth: float = 40.0, lock_force: float = 1e4,
                 solver_iterations: int = 20, configuration: Mapping[str, float] | None = None,
                 path_tolerance: Mapping[str, float] | None = None,
                 on_abort: Callable[[PathAbort], None] | None = None) -> None:
        if world.grasp is None:
            raise SimulationError(f'{world.name}: robot pr2 needs a grasp entry in the world file '
                                  '(which joint\'s part the gripper holds, and where)')
        if not (math.isfinite(time_step) and 0.0 < time_step <= 0.01):
            raise SimulationError(f'time_step: need a value in (0, 0.01] s, got {time_step!r}')
        self.world = world
        self.grasp = world.grasp
        self.time_step = float(time_step)
        tolerance = dict(PATH_TOLERANCE)
        for name, value in (path_tolerance or {}).items():
            if name not in tolerance:
                raise SimulationError(f'path_tolerance: unknown arm joint {name!r}; the arm has '
                                      f'{", ".join(ARM_JOINTS)}')
            if not (math.isfinite(value) and value > 0.0):
                raise SimulationError(f'path_tolerance of {name}: need a finite value > 0 rad, got {value!r}')
            tolerance[name] = float(value)
        self.path_tolerance = tolerance
        self.aborts: list[PathAbort] = []
        self._on_abort = on_abort
        self.lock_force = float(lock_force)
        self.bandwidth = float(bandwidth)
        self._rng = np.random.default_rng(seed)
        self.set_noise(force_noise=force_noise, torque_noise=torque_noise, force_bias=force_bias,
                       torque_bias=torque_bias)
        self.robot_description = robot_description()
        position, orientation, torso = base_pose(self.grasp)
        frozen = dict(FROZEN)
        frozen['torso_lift_joint'] = torso
        self._prepared = prepare_urdf(self.robot_description, frozen, ARM_JOINTS)
        self._steps = 0
        self._clients: list[int] = []
        self._finalizer = weakref.finalize(self, _disconnect, self._clients)
        client = pybullet.connect(pybullet.DIRECT)
        self._clients.append(client)
        self.client = client
        pybullet.setPhysicsEngineParameter(fixedTimeStep=self.time_step, numSolverIterations=solver_iterations,
                                           physicsClientId=client)
        pybullet.setGravity(0.0, 0.0, 0.0, physicsClientId=client)
        self.robot = _load(self._prepared.text, client, position, orientation,
                           pybullet.URDF_MERGE_FIXED_LINKS | pybullet.URDF_USE_INERTIA_FROM_FILE)
        index = {pybullet.getJointInfo(self.robot, k, physicsClientId=client)[1].decode(): k
                 for k in range(pybullet.getNumJoints(self.robot, physicsClientId=client))}
        self._arm = [index[name] for name in ARM_JOINTS]
        self._wrist = index['r_wrist_roll_joint']      # its child link is r_wrist_roll_link with the whole hand
        self._limits = np.array([self._prepared.efforts[name] for name in ARM_JOINTS])
        for link in range(-1, pybullet.getNumJoints(self.robot, physicsClientId=client)):
            pybullet.setCollisionFilterGroupMask(self.robot, link, 0, 0, physicsClientId=client)
            pybullet.changeDynamics(self.robot, link, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0,
                                    physicsClientId=client)
        self._build_furniture(configuration or {})
        start = self._start_arm()
        self._grip()
        self._gains(start)
        self._trajectory: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        self._reference = start.copy()
        self._now = start.copy()           # the reference at the current time
        self._integral = np.zeros(len(ARM_JOINTS))
        self._q = start.copy()
        self._v = np.zeros(len(ARM_JOINTS))
        self._tau = np.zeros(len(ARM_JOINTS))
        self._last = self._bias.copy()
        self.hand_mass, self._com_in_wrist = _hand_inertia(self._prepared.text)

    # ------------------------------------------------------------------ set-up

    def set_noise(self, *, force_noise: float, torque_noise: float, force_bias: Iterable[float],
                  torque_bias: Iterable[float]) -> None:
        """Change the F/T sensor model: noise standard deviations and biases of force and torque."""
        noise = np.array([force_noise] * 3 + [torque_noise] * 3, dtype=np.float64)
        bias = np.array([*force_bias, *torque_bias], dtype=np.float64)
        if bias.shape != (6,) or not np.all(np.isfinite(bias)) or not np.all(np.isfinite(noise)) or \
                not np.all(noise >= 0.0):
            raise SimulationError(f'F/T noise must be finite and >= 0 and the biases three finite numbers each, '
                                  f'got noise {force_noise!r}, {torque_noise!r}, bias {bias.tolist()!r}')
        self._noise, self._bias = noise, bias

    def _build_furniture(self, configuration: Mapping[str, float]) -> None:
        """Load the grasped piece; set every joint's start position and motor."""
        client = self.client
        piece = next(p for p in pieces(self.world) if self.grasp.joint in p.joints)
        self.piece = piece
        self.body = _load(piece_urdf(self.world, piece), client, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0),
                          pybullet.URDF_USE_INERTIA_FROM_FILE)
        index = {pybullet.getJointInfo(self.body, k, physicsClientId=client)[1].decode(): k
                 for k in range(pybullet.getNumJoints(self.body, physicsClientId=client))}
        self._index = [index[name] for name in piece.joints]
        for link in range(-1, pybullet.getNumJoints(self.body, physicsClientId=client)):
            pybullet.setCollisionFilterGroupMask(self.body, link, 0, 0, physicsClientId=client)
            pybullet.changeDynamics(self.body, link, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0,
                                    physicsClientId=client)
        self._config = {joint.name: float(configuration.get(joint.name, joint.lower)) for joint in self.world.joints}
        for name, value in configuration.items():
            joint = self.world.joint(name)
            if not (math.isfinite(value) and joint.lower <= value <= joint.upper):
                raise SimulationError(f'configuration: {name}: {value!r} is outside [{joint.lower:g}, {joint.upper:g}]')
        self._lower = np.array([self.world.joint(name).lower for name in piece.joints])
        for name, k in zip(piece.joints, self._index):
            pybullet.resetJointState(self.body, k, self._config[name] - self.world.joint(name).lower, 0.0,
                                     physicsClientId=client)
        edges: dict[str, set[float]] = {name: set() for name in piece.joints}
        for lock in self.world.locks:
            if lock.master in edges:
                edges[lock.master].update(end for window in lock.free_when for end in window)
        for name in piece.joints:
            edges[name].update(end for band in self.world.joint(name).feedback for end in (band.lower, band.upper))
        self._edges = [sorted(edges[name]) for name in piece.joints]
        self._keys = [self._key(k, self._config[name]) for k, name in enumerate(piece.joints)]
        self._locked: dict[str, bool] = {}
        self._update_motors()

    def _key(self, k: int, q: float) -> int:
        """Which interval between the edges of piece joint k holds q (an edge counts as its own interval)."""
        return bisect_left(self._edges[k], q) + bisect_right(self._edges[k], q)

    def _update_motors(self) -> None:
        """Friction for free joints at their position, the lock motor for locked ones."""
        for name, k in zip(self.piece.joints, self._index):
            joint = self.world.joint(name)
            q = self._config[name]
            locked = self.world.is_locked(name, self._config)
            self._locked[name] = locked
            if locked:
                pybullet.setJointMotorControl2(self.body, k, pybullet.POSITION_CONTROL, targetPosition=q - joint.lower,
                                               targetVelocity=0.0, force=self.lock_force, positionGain=1.0,
                                               velocityGain=1.0, physicsClientId=self.client)
            else:
                clamped = min(max(q, joint.lower), joint.upper)
                pybullet.setJointMotorControl2(self.body, k, pybullet.VELOCITY_CONTROL, targetVelocity=0.0,
                                               force=float(joint.friction_at(clamped)), physicsClientId=self.client)

    def _grasp_pose(self) -> tuple[list[float], list[float]]:
        """The grasp frame in the world at the start configuration: position and quaternion."""
        from jointdep_core.kinematics.furniture import grasp_rotation   # numpy only: no Pinocchio needed
        link = self._index[self.piece.joints.index(self.grasp.joint)]
        state = pybullet.getLinkState(self.body, link, computeForwardKinematics=True, physicsClientId=self.client)
        joint = self.world.joint(self.grasp.joint)
        at_rest = np.array(self.grasp.position) - np.array(joint.position)   # grasp point in the part's frame
        part = Rotation.from_quat(state[5])
        position = np.array(state[4]) + part.apply(at_rest)
        rotation = part * Rotation.from_matrix(grasp_rotation(self.grasp))
        return position.tolist(), rotation.as_quat().tolist()

    def _start_arm(self) -> NDArray[np.float64]:
        """Arm joint positions inside the limits that put the tool frame on the grasp frame (from ARM_SEED)."""
        from jointdep_core.kinematics import KinematicsError, RobotModel
        position, quaternion = self._grasp_pose()
        base = pybullet.getBasePositionAndOrientation(self.robot, physicsClientId=self.client)
        inverse = pybullet.invertTransform(*base)
        place, turn = pybullet.multiplyTransforms(inverse[0], inverse[1], position, quaternion)
        seed = dict(self._prepared.frozen)
        seed.update(zip(ARM_JOINTS, ARM_SEED))
        try:
            solution = RobotModel(self.robot_description).inverse(
                seed, 'r_gripper_tool_frame', (Rotation.from_quat(turn).as_matrix(), np.array(place)), ARM_JOINTS,
                iterations=500)
        except KinematicsError as exc:
            raise SimulationError(f'{self.world.name}: robot pr2 cannot reach the grasp at '
                                  f'{self.grasp.position}: {exc}') from exc
        start = np.array([solution[name] for name in ARM_JOINTS], dtype=np.float64)
        for k, value in zip(self._arm, start):
            pybullet.resetJointState(self.robot, k, float(value), 0.0, physicsClientId=self.client)
        return start

    def _grip(self) -> None:
        """Weld the hand to the part at the tool point (constraint frames relative to the links' inertial frames)."""
        client = self.client
        wrist = pybullet.getLinkState(self.robot, self._wrist, computeForwardKinematics=True, physicsClientId=client)
        tool = pybullet.multiplyTransforms(wrist[4], wrist[5], TOOL_OFFSET, (0.0, 0.0, 0.0, 1.0))
        link = self._index[self.piece.joints.index(self.grasp.joint)]
        part = pybullet.getLinkState(self.body, link, computeForwardKinematics=True, physicsClientId=client)
        inverse = pybullet.invertTransform(part[0], part[1])
        child = pybullet.multiplyTransforms(inverse[0], inverse[1], *tool)
        inverse = pybullet.invertTransform(wrist[0], wrist[1])
        parent = pybullet.multiplyTransforms(inverse[0], inverse[1], *tool)
        self._constraint = pybullet.createConstraint(
            self.robot, self._wrist, self.body, link, pybullet.JOINT_FIXED, (0.0, 0.0, 0.0), parent[0], child[0],
            parent[1], child[1], physicsClientId=client)
        pybullet.changeConstraint(self._constraint, maxForce=_RIGID, physicsClientId=client)
        # the constraint's torque comes in its parent frame: rotate it into the wrist link's axes
        inertial = pybullet.getDynamicsInfo(self.robot, self._wrist, physicsClientId=client)
        com_rotation = Rotation.from_quat(inertial[4])
        self._frame_to_wrist = (com_rotation * Rotation.from_quat(parent[1])).as_matrix()

    def _gains(self, start: NDArray[np.float64]) -> None:
        """PID gains per arm joint from the mass matrix's diagonal: a triple pole at the bandwidth."""
        client = self.client
        pybullet.setJointMotorControlArray(self.robot, self._arm, pybullet.VELOCITY_CONTROL,
                                           forces=[0.0] * len(self._arm), physicsClientId=client)
        full = pybullet.calculateMassMatrix(self.robot, start.tolist(), physicsClientId=client)
        inertia = np.diag(np.array(full))[:len(self._arm)]
        omega = self.bandwidth
        self._kp, self._kd, self._ki = 3.0 * inertia * omega ** 2, 3.0 * inertia * omega, inertia * omega ** 3
        self._integral_limit = np.array(INTEGRAL_CLAMP) / self._ki      # [rad s]

    # ------------------------------------------------------------------ queries

    @property
    def time(self) -> float:
        """Simulated time since the start [s]."""
        return self._steps * self.time_step

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Every movable joint of the PR2's URDF (what /joint_states names), file order."""
        return self._prepared.movable

    @property
    def names(self) -> tuple[str, ...]:
        """The names of `joint_states` (the robot's joints, not the furniture's: the robot does not know those)."""
        return self._prepared.movable

    @property
    def moving(self) -> bool:
        """Whether the arm is following a trajectory."""
        return self._trajectory is not None

    def joint_states(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Positions, velocities and efforts of `joint_names` (frozen joints: their value, 0, 0)."""
        arm = dict(zip(ARM_JOINTS, zip(self._q, self._v, self._tau)))
        rows = [arm.get(name, (self._prepared.frozen.get(name, 0.0), 0.0, 0.0)) for name in self.joint_names]
        values = np.array(rows, dtype=np.float64).reshape(-1, 3)
        return values[:, 0].copy(), values[:, 1].copy(), values[:, 2].copy()

    def arm_positions(self) -> dict[str, float]:
        """The right arm's joint positions by name."""
        return dict(zip(ARM_JOINTS, self._q.tolist()))

    def robot_positions(self) -> dict[str, float]:
        """Every movable joint's position by name (what a joint state message carries)."""
        return dict(zip(self.joint_names, self.joint_states()[0].tolist()))

    def configuration(self) -> dict[str, float]:
        """Ground truth: the furniture joints' positions (clamped to their limits)."""
        return {joint.name: min(max(self._config[joint.name], joint.lower), joint.upper) for joint in self.world.joints}

    def raw_configuration(self) -> dict[str, float]:
        """Ground truth as pybullet has it (not clamped)."""
        return dict(self._config)

    def locked(self, joint: str) -> bool:
        """Ground truth: whether `joint` is locked at the current configuration."""
        return self.world.is_locked(joint, self.configuration())

    def wrench(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The latest F/T sample: force [N] and torque [N m] in r_wrist_roll_link."""
        return self._last[:3].copy(), self._last[3:].copy()

    @property
    def following(self) -> bool:
        """Whether a trajectory is still being followed (its last waypoint not yet passed)."""
        return self._trajectory is not None

    # ------------------------------------------------------------------ commands

    def follow(self, joints: Sequence[str], times: Sequence[float], positions: Sequence[Sequence[float]]) -> None:
        """Follow a joint trajectory from now (times after now [s]); empty: hold the arm where it is now.

        Like a joint trajectory controller: joints not named keep their current reference. Raises
        SimulationError for unknown joints, decreasing times or a shape mismatch.
        """
        if not times:
            self._trajectory = None
            self._reference = self._q.copy()
            self._now = self._q.copy()
            self._integral[:] = 0.0          # a new goal: what was integrated against the old one is dropped
            return
        unknown = [name for name in joints if name not in ARM_JOINTS]
        if unknown:
            raise SimulationError(f'trajectory: unknown arm joint {unknown[0]!r}; the arm has {", ".join(ARM_JOINTS)}')
        table = np.array(positions, dtype=np.float64)
        stamps = np.array(times, dtype=np.float64)
        if table.shape != (len(stamps), len(joints)) or not np.all(np.isfinite(table)):
            raise SimulationError(f'trajectory: positions of shape {table.shape}, expected ({len(stamps)}, '
                                  f'{len(joints)}) finite values')
        if np.any(np.diff(stamps) <= 0.0) or stamps[0] < 0.0:
            raise SimulationError('trajectory: times must increase from >= 0')
        columns = [ARM_JOINTS.index(name) for name in joints]
        full = np.tile(self._now, (len(stamps) + 1, 1))
        full[1:, columns] = table
        stamps = np.concatenate([[0.0], stamps if stamps[0] > 0.0 else stamps + 1e-9])
        self._trajectory = (self.time + stamps, full)

    def _abort(self, t: float, joint: int, error: float, q: NDArray[np.float64]) -> None:
        """A joint is off its path beyond its tolerance: drop the trajectory, hold the arm where it is."""
        assert self._trajectory is not None
        into = t - float(self._trajectory[0][0])
        self._trajectory = None
        self._reference = q.copy()
        abort = PathAbort(t, ARM_JOINTS[joint], float(error), self.path_tolerance[ARM_JOINTS[joint]], into)
        self.aborts.append(abort)
        if self._on_abort is not None:
            self._on_abort(abort)

    def _segment(self, t: float) -> tuple[list[float], list[float], float, float]:
        """The trajectory segment holding time t: its start positions and slopes, its start and end time."""
        hold = self._reference.tolist()
        if self._trajectory is None:
            return hold, [0.0] * len(hold), -math.inf, math.inf
        stamps, table = self._trajectory
        if t >= stamps[-1]:
            self._reference = table[-1].copy()
            self._trajectory = None
            return table[-1].tolist(), [0.0] * len(hold), -math.inf, math.inf
        k = max(0, int(np.searchsorted(stamps, t, side='right')) - 1)
        slope = (table[k + 1] - table[k]) / (stamps[k + 1] - stamps[k])
        return table[k].tolist(), slope.tolist(), float(stamps[k]), float(stamps[k + 1])

    # ------------------------------------------------------------------ time

    def step(self, n: int = 1) -> WrenchSamples:
        """Advance n physics steps; the F/T sample after each (force [N], torque [N m], r_wrist_roll_link)."""
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise SimulationError(f'step: n must be an integer >= 0, got {n!r}')
        client, robot, body, arm, wrist = self.client, self.robot, self.body, self._arm, self._wrist
        constraint = self._constraint
        raw: list[tuple[float, ...]] = []
        orientation: list[tuple[float, ...]] = []
        dt = self.time_step
        gains = list(zip(self._kp.tolist(), self._kd.tolist(), self._ki.tolist(), self._limits.tolist(),
                         self._integral_limit.tolist()))
        joint_states = pybullet.getJointStates
        command = pybullet.setJointMotorControlArray
        torque_mode = pybullet.TORQUE_CONTROL
        stepper = pybullet.stepSimulation
        constraint_state = pybullet.getConstraintState
        link_state = pybullet.getLinkState
        names, indices, lower, edges = self.piece.joints, self._index, self._lower.tolist(), self._edges
        q, v, integral = self._q.tolist(), self._v.tolist(), self._integral.tolist()
        tau = self._tau.tolist()
        tolerances = [self.path_tolerance[name] for name in ARM_JOINTS]
        base, slope, begin, finish = self._segment((self._steps + 1) * dt)
        arm_range = range(len(arm))
        for _ in range(n):
            t = (self._steps + 1) * dt
            if t >= finish:
                base, slope, begin, finish = self._segment(t)
            elapsed = t - begin if begin > -math.inf else 0.0
            errors = [base[j] + slope[j] * elapsed - q[j] for j in arm_range]
            if self._trajectory is not None:
                off = [j for j in arm_range if abs(errors[j]) > tolerances[j]]
                if off:
                    self._abort(t, off[0], errors[off[0]], np.array(q))
                    integral = [0.0] * len(arm)
                    base, slope, begin, finish = self._segment(t)
                    elapsed = 0.0
                    errors = [0.0] * len(arm)
            for j in arm_range:
                kp, kd, ki, limit, clamp = gains[j]
                error = errors[j]
                effort = kp * error + kd * (slope[j] - v[j]) + ki * integral[j]
                if effort >= limit:
                    effort = limit
                elif effort <= -limit:
                    effort = -limit
                else:
                    integral[j] = min(max(integral[j] + error * dt, -clamp), clamp)
                tau[j] = effort
            command(robot, arm, torque_mode, forces=tau, physicsClientId=client)
            stepper(physicsClientId=client)
            self._steps += 1
            states = joint_states(robot, arm, physicsClientId=client)
            q = [state[0] for state in states]
            v = [state[1] for state in states]
            raw.append(constraint_state(constraint, physicsClientId=client))
            orientation.append(link_state(robot, wrist, physicsClientId=client)[5])
            crossed = False
            for j, state in enumerate(joint_states(body, indices, physicsClientId=client)):
                value = state[0] + lower[j]
                self._config[names[j]] = value
                if edges[j]:
                    key = bisect_left(edges[j], value) + bisect_right(edges[j], value)
                    if key != self._keys[j]:
                        self._keys[j] = key
                        crossed = True
            if crossed:
                self._update_motors()
        self._q, self._v = np.array(q), np.array(v)
        self._integral, self._tau = np.array(integral), np.array(tau)
        elapsed = self.time - begin if begin > -math.inf else 0.0
        self._now = np.array(base) + np.array(slope) * elapsed
        wrench = self._measured(np.array(raw).reshape(-1, 6), np.array(orientation).reshape(-1, 4)) if n \
            else np.zeros((0, 6))
        if n:
            self._last = wrench[-1].copy()
        times = (self._steps - n + np.arange(1, n + 1)) * dt
        return WrenchSamples(times, wrench[:, :3], wrench[:, 3:])

    def _measured(self, raw: NDArray[np.float64], orientation: NDArray[np.float64]) -> NDArray[np.float64]:
        """F/T readings in r_wrist_roll_link from raw constraint readings and the wrist orientations (n, 4)."""
        count = raw.shape[0]
        world_to_wrist = Rotation.from_quat(orientation).inv()
        # the wrench the hand applies to the part, at the tool point
        force = world_to_wrist.apply(-raw[:, :3])
        torque = -raw[:, 3:] @ self._frame_to_wrist.T
        # moved to the wrist origin: M_wrist = M_tool + (tool - wrist) x F
        torque = torque + cross(np.array(TOOL_OFFSET), force)
        # plus what holds the hand's weight up: m g upwards at the hand's centre of mass
        support = world_to_wrist.apply(np.tile([0.0, 0.0, self.hand_mass * GRAVITY], (count, 1)))
        force = force + support
        torque = torque + cross(self._com_in_wrist, support)
        noise = self._rng.standard_normal((count, 6)) * self._noise + self._bias
        return np.hstack([force, torque]) + noise

    def close(self) -> None:
        """Disconnect the physics client."""
        self._finalizer()

    def __enter__(self) -> Pr2World:
        """Use as a context manager that closes the client."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Close the client."""
        self.close()


def _hand_inertia(text: str) -> tuple[float, NDArray[np.float64]]:
    """Mass [kg] and centre of mass (in r_wrist_roll_link) of the links beyond the wrist roll joint.

    Read from the URDF loaded without merging fixed links (pybullet's merged link keeps the mass but
    not the centre of mass of what it merged).
    """
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = _load(text, client, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), pybullet.URDF_USE_INERTIA_FROM_FILE)
        count = pybullet.getNumJoints(body, physicsClientId=client)
        parents = {k: pybullet.getJointInfo(body, k, physicsClientId=client)[16] for k in range(count)}
        names = {pybullet.getJointInfo(body, k, physicsClientId=client)[12].decode(): k for k in range(count)}
        wrist = names[WRIST_LINK]
        hand = [k for k in range(count) if _descends(k, wrist, parents)]
        frame = pybullet.getLinkState(body, wrist, computeForwardKinematics=True, physicsClientId=client)
        to_wrist = pybullet.invertTransform(frame[4], frame[5])
        mass, moment = 0.0, np.zeros(3)
        for k in hand:
            link_mass = float(pybullet.getDynamicsInfo(body, k, physicsClientId=client)[0])
            centre = pybullet.getLinkState(body, k, computeForwardKinematics=True, physicsClientId=client)[0]
            local = pybullet.multiplyTransforms(to_wrist[0], to_wrist[1], centre, (0.0, 0.0, 0.0, 1.0))[0]
            mass += link_mass
            moment += link_mass * np.array(local)
        return mass, moment / mass
    finally:
        pybullet.disconnect(client)


def _descends(link: int, ancestor: int, parents: Mapping[int, int]) -> bool:
    """Whether `link` is `ancestor` or lies beyond it."""
    while link >= 0:
        if link == ancestor:
            return True
        link = parents[link]
    return False


def _load(text: str, client: int, position: Sequence[float], orientation: Sequence[float], flags: int) -> int:
    """Load URDF text as a fixed-base body (pybullet reads URDF only from files: a temporary one)."""
    handle, path = tempfile.mkstemp(suffix='.urdf', prefix='jointdep_pr2_')
    try:
        with os.fdopen(handle, 'w', encoding='utf-8') as stream:
            stream.write(text)
        return int(pybullet.loadURDF(path, list(position), list(orientation), useFixedBase=True, flags=flags,
                                     physicsClientId=client))
    finally:
        os.unlink(path)


def _disconnect(clients: list[int]) -> None:
    """Disconnect physics clients (also run when a Pr2World is garbage-collected)."""
    for client in clients:
        if pybullet.isConnected(client):
            pybullet.disconnect(client)
    clients.clear()
