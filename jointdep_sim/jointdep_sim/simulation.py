"""The headless pybullet simulation of a world: furniture that resists and locks, a hand that moves and feels it.

`Simulation` is the Python API the batch experiments and the fake_pr2 node share. Each furniture
piece (see urdf.py) lives in its own DIRECT physics client with its own gripper, so a step only
costs the piece whose joint is being driven: nothing acts on the others (no gravity, no contact),
they stay exactly at rest and are not stepped. Time advances for the whole world all the same.

Resistance: every free joint has a velocity motor with target 0 whose maximum force is the joint's
`friction_at` its current position (Coulomb friction that changes at the feedback ranges). Locks:
a slave whose master is outside every `free_when` range is held by a position motor with
`lock_force`; it is released the step its master enters a free range. Both are updated only when
the driven joint crosses a range end, so the per-step cost is the physics step, the controller
and two readings.

The wrench is measured: the reaction of the grasp constraint (hand.py), in the wrist frame
`r_wrist_roll_link`, as the wrench the hand applies to the part, plus Gaussian noise and a bias.
"""

from __future__ import annotations

import math
import os
import tempfile
import weakref
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import partial
from typing import cast

import numpy as np
import pybullet
from jointdep_core.world import Joint, World
from numpy.typing import NDArray

from jointdep_sim.drive import Drive
from jointdep_sim.errors import SimulationError
from jointdep_sim.hand import Hand
from jointdep_sim.profile import Profile
from jointdep_sim.trajectory import Ramp
from jointdep_sim.urdf import Piece, piece_urdf, pieces

__all__ = ['MoveResult', 'Simulation', 'WrenchSamples']

_CHUNK = 2000            # steps per batch inside move()
_LIMIT_SLACK = 1e-9      # targets this far outside a limit still count as on it
_ACCELERATION_SHARE = 0.5  # share of the effort limit the reference acceleration may take


@dataclass(frozen=True)
class MoveResult:
    """Outcome of a motion: whether every joint reached its target, the configuration reached, and why not."""

    reached: bool
    configuration: dict[str, float]
    message: str


@dataclass(frozen=True, eq=False)
class WrenchSamples:
    """Wrist wrench samples of consecutive physics steps: time [s] after each step, force [N], torque [N m]."""

    t: NDArray[np.float64]
    force: NDArray[np.float64]
    torque: NDArray[np.float64]

    def __len__(self) -> int:
        """Number of samples."""
        return int(self.t.shape[0])


@dataclass
class _Body:
    """One furniture piece in its own physics client."""

    piece: Piece
    client: int
    body: int
    hand: Hand
    index: dict[str, int]


@dataclass
class _JointSim:
    """Runtime data of one joint."""

    joint: Joint
    body: _Body
    index: int
    edges: tuple[float, ...]          # feedback range ends and, as a master, free_when ends
    slaves: tuple[str, ...]
    moving: list[tuple[int, int]] = field(default_factory=list)   # its link and those mounted on it
    locked: bool = False


@dataclass
class _Plan:
    """A move in progress: joints still to drive, failures to retry once, and the motion underway."""

    queue: list[tuple[str, float]]
    max_velocity: float | None
    failed: list[tuple[str, float, str]] = field(default_factory=list)
    retried: bool = False
    progress: bool = False
    drive: Drive | None = None


class Simulation:
    """A world in pybullet (DIRECT): move, sweep and query joints, step time, read the wrist wrench.

    Settings (keyword-only, SI units): `time_step` of the physics [s]; Gaussian sensor noise
    `force_noise` [N] and `torque_noise` [N m] (standard deviations per component) and constant
    `force_bias` / `torque_bias`; the arm's effort limits `force_limit` [N] (prismatic joints) and
    `torque_limit` [N m] (revolute); default speeds `linear_velocity` [m/s] and `angular_velocity`
    [rad/s]; `ramp_time` to reach them [s] (longer for heavy parts: the reference acceleration takes
    at most half the effort limit); `linear_tolerance` [m] / `angular_tolerance` [rad] for a
    target to count as reached; the controller's `bandwidth` [rad/s]; `lock_force` with which a lock
    holds [N | N m]; `configuration`, start positions of some joints (others start at their lower
    limit). Everything random comes from `numpy.random.default_rng`: seeded by `seed` at reset and by
    (seed, motion number) at the start of every motion, so a motion feels the same however long the
    robot idled before it.
    """

    def __init__(self, world: World, *, seed: int = 0, time_step: float = 1e-3,
                 force_noise: float = 0.05, torque_noise: float = 0.002,
                 force_bias: Iterable[float] = (0.0, 0.0, 0.0), torque_bias: Iterable[float] = (0.0, 0.0, 0.0),
                 force_limit: float = 40.0, torque_limit: float = 4.0,
                 linear_velocity: float = 0.15, angular_velocity: float = 1.5, ramp_time: float = 0.1,
                 linear_tolerance: float = 1e-3, angular_tolerance: float = math.radians(0.5),
                 bandwidth: float = 80.0, lock_force: float = 1e4,
                 configuration: Mapping[str, float] | None = None) -> None:
        for label, value in (('time_step', time_step), ('force_limit', force_limit),
                             ('torque_limit', torque_limit), ('linear_velocity', linear_velocity),
                             ('angular_velocity', angular_velocity), ('ramp_time', ramp_time),
                             ('linear_tolerance', linear_tolerance), ('angular_tolerance', angular_tolerance),
                             ('bandwidth', bandwidth), ('lock_force', lock_force)):
            _check_positive(label, value)
        if time_step > 0.01:
            raise SimulationError(f'time_step: {time_step} s is too coarse for the controller (at most 0.01 s)')
        self.world = world
        self.time_step = float(time_step)
        self.force_limit = float(force_limit)
        self.torque_limit = float(torque_limit)
        self.velocities = (float(linear_velocity), float(angular_velocity))
        self.ramp_time = float(ramp_time)
        self.tolerances = (float(linear_tolerance), float(angular_tolerance))
        self.bandwidth = float(bandwidth)
        self.lock_force = float(lock_force)
        self.set_noise(force_noise=force_noise, torque_noise=torque_noise, force_bias=force_bias,
                       torque_bias=torque_bias)
        self._bodies: list[_Body] = []
        self._joints: dict[str, _JointSim] = {}
        self._finalizer = weakref.finalize(self, _disconnect, [])
        self.reset(seed, configuration)

    # ------------------------------------------------------------------ set-up

    def set_noise(self, *, force_noise: float, torque_noise: float, force_bias: Iterable[float],
                  torque_bias: Iterable[float]) -> None:
        """Change the sensor model: noise standard deviations and biases of force and torque."""
        for label, value in (('force_noise', force_noise), ('torque_noise', torque_noise)):
            if not (math.isfinite(value) and value >= 0.0):
                raise SimulationError(f'{label}: need a finite value >= 0, got {value!r}')
        bias = []
        for label, values in (('force_bias', force_bias), ('torque_bias', torque_bias)):
            triple = [float(v) for v in values]
            if len(triple) != 3 or not all(math.isfinite(v) for v in triple):
                raise SimulationError(f'{label}: need three finite numbers, got {triple!r}')
            bias += triple
        self._noise = np.array([force_noise] * 3 + [torque_noise] * 3, dtype=np.float64)
        self._bias = np.array(bias, dtype=np.float64)

    def reset(self, seed: int = 0, configuration: Mapping[str, float] | None = None) -> None:
        """Rebuild the world at `configuration` (others at their lower limits), time 0, noise seeded by `seed`."""
        start = self._validated(configuration or {}, 'configuration')
        self.close()
        self._seed = seed
        self._motions = 0
        self._rng = np.random.default_rng(seed)
        self._steps = 0
        self._plan: _Plan | None = None
        self._result: MoveResult | None = None
        self._recording: str | None = None
        self._record: list[NDArray[np.float64]] = []
        names = self.world.names
        self._q = np.array([start.get(name, self.world.joint(name).lower) for name in names], dtype=np.float64)
        self._v = np.zeros(len(names))
        self._effort = np.zeros(len(names))
        self._last = self._bias.copy()
        self._build()

    def _build(self) -> None:
        """One DIRECT client per piece with its furniture body and a gripper; motors set from the locks."""
        clients: list[int] = []
        self._finalizer = weakref.finalize(self, _disconnect, clients)
        masters: dict[str, list[str]] = {}
        edges: dict[str, set[float]] = {joint.name: set() for joint in self.world.joints}
        for lock in self.world.locks:
            masters.setdefault(lock.master, []).append(lock.slave)
            edges[lock.master].update(end for window in lock.free_when for end in window)
        for joint in self.world.joints:
            edges[joint.name].update(end for band in joint.feedback for end in (band.lower, band.upper))
        for piece in pieces(self.world):
            client = pybullet.connect(pybullet.DIRECT)
            clients.append(client)
            pybullet.setPhysicsEngineParameter(fixedTimeStep=self.time_step, numSolverIterations=50,
                                               physicsClientId=client)
            pybullet.setGravity(0.0, 0.0, 0.0, physicsClientId=client)
            body = _load_urdf(piece_urdf(self.world, piece), client)
            index = {}
            for k in range(pybullet.getNumJoints(body, physicsClientId=client)):
                index[pybullet.getJointInfo(body, k, physicsClientId=client)[1].decode()] = k
            for k in range(-1, len(index)):
                pybullet.changeDynamics(body, k, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0,
                                        physicsClientId=client)
            holder = _Body(piece, client, body, Hand(client), index)
            self._bodies.append(holder)
            for name in piece.joints:
                joint = self.world.joint(name)
                self._joints[name] = _JointSim(joint, holder, index[name], tuple(sorted(edges[name])),
                                               tuple(masters.get(name, ())))
                pybullet.resetJointState(body, index[name], self._q[self.world.index(name)] - joint.lower,
                                         0.0, physicsClientId=client)
        for name, state in self._joints.items():
            mounted = [other for other in self._joints.values() if self._carried_by(other.joint, name)]
            state.moving = [(state.body.body, other.index) for other in mounted]
            self._set_motor(state, self.world.is_locked(name, self.configuration()))

    def _carried_by(self, joint: Joint, ancestor: str) -> bool:
        """Whether `joint` is `ancestor` or mounted (through parents) on it."""
        name: str | None = joint.name
        while name is not None:
            if name == ancestor:
                return True
            name = self.world.joint(name).parent
        return False

    def close(self) -> None:
        """Disconnect every physics client (the object is unusable until `reset`)."""
        self._finalizer()
        self._bodies = []
        self._joints = {}

    def __enter__(self) -> Simulation:
        """Use as a context manager that closes the clients."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Close the clients."""
        self.close()

    # ------------------------------------------------------------------ queries

    @property
    def time(self) -> float:
        """Simulated time since the last reset [s]."""
        return self._steps * self.time_step

    @property
    def names(self) -> tuple[str, ...]:
        """Joint names in world order."""
        return self.world.names

    def configuration(self) -> dict[str, float]:
        """Current joint positions (clamped to the limits) by name."""
        return {name: min(max(float(q), joint.lower), joint.upper)
                for name, q, joint in zip(self.world.names, self._q, self.world.joints, strict=True)}

    def joint_states(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Positions, velocities and efforts of all joints in world order (effort: measured, driven joint only)."""
        lower, upper = self.world.lower, self.world.upper
        return np.clip(self._q, lower, upper), self._v.copy(), self._effort.copy()

    def locked(self, joint: str) -> bool:
        """Ground truth: whether `joint` is locked at the current configuration."""
        self._state(joint)
        return self.world.is_locked(joint, self.configuration())

    def wrench(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The latest wrist wrench sample: force [N] and torque [N m] in the wrist frame."""
        return self._last[:3].copy(), self._last[3:].copy()

    @property
    def moving(self) -> bool:
        """Whether a motion started with `begin_move` is still underway."""
        return self._plan is not None

    @property
    def result(self) -> MoveResult | None:
        """Outcome of the last motion that ended (None before the first)."""
        return self._result

    # ------------------------------------------------------------------ motion

    def begin_move(self, targets: Mapping[str, float], *, max_velocity: float | None = None) -> None:
        """Start driving the joints to `targets`, one after another in the given order; `step` carries it out.

        A joint that fails (locked) is tried once more after the others if any of them moved.
        Raises SimulationError naming an unknown joint, a target outside the limits, a bad speed,
        or a motion already underway.
        """
        if self._plan is not None:
            raise SimulationError('a motion is already underway; cancel it or wait for it to end')
        checked = self._validated(targets, 'targets')
        if max_velocity is not None and not (math.isfinite(max_velocity) and max_velocity > 0.0):
            raise SimulationError(f'max_velocity: need a finite value > 0 (or None), got {max_velocity!r}')
        self._result = None
        # each motion's sensor noise depends only on (seed, motion number), not on how long the robot idled
        self._rng = np.random.default_rng(np.random.SeedSequence([self._seed, self._motions]))
        self._motions += 1
        self._plan = _Plan(list(checked.items()), max_velocity)
        self._next_drive()

    def cancel_move(self, message: str = 'cancelled') -> None:
        """Stop the motion now; its result is not reached, with `message`."""
        plan = self._plan
        if plan is None:
            return
        if plan.drive is not None:
            plan.drive.stop(message)
            self._end_drive(plan.drive)
        self._result = MoveResult(False, self.configuration(), message)
        self._plan = None

    def move(self, targets: Mapping[str, float], *, max_velocity: float | None = None) -> MoveResult:
        """Drive the joints to `targets` (see begin_move) and return the outcome."""
        self.begin_move(targets, max_velocity=max_velocity)
        while self._plan is not None:
            self._advance(_CHUNK, until_idle=True)
        return cast(MoveResult, self._result)

    def sweep(self, joint: str, *, max_velocity: float | None = None) -> Profile:
        """Drive `joint` over its full range and back (lower -> upper -> lower) and return what was felt.

        The joint is first brought to its lower limit (not recorded).
        """
        state = self._state(joint)
        lower, upper = state.joint.lower, state.joint.upper
        self.move({joint: lower}, max_velocity=max_velocity)
        self._recording, self._record = joint, []
        try:
            up = self.move({joint: upper}, max_velocity=max_velocity)
            down = self.move({joint: lower}, max_velocity=max_velocity)
        finally:
            self._recording = None
        rows = np.concatenate(self._record, axis=1) if self._record else np.zeros((4, 0))
        self._record = []
        return Profile(joint, rows[0], rows[1], rows[2], rows[3], up.reached and down.reached)

    # ------------------------------------------------------------------ time

    def step(self, n: int = 1) -> WrenchSamples:
        """Advance the world n physics steps; returns the wrist wrench measured after each."""
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise SimulationError(f'step: n must be an integer >= 0, got {n!r}')
        return self._advance(n, until_idle=False)

    def _advance(self, n: int, *, until_idle: bool) -> WrenchSamples:
        """Up to n steps; with `until_idle`, stop early when no motion is left."""
        wrench = np.zeros((n, 6))
        position = np.empty(n)
        velocity = np.empty(n)
        raw = np.empty((n, 6))
        done = 0
        while done < n:
            drive = self._plan.drive if self._plan is not None else None
            if drive is None:
                if until_idle:
                    n = done
                    break
                wrench[done:] += self._sample_noise(n - done)
                self._steps += n - done
                break
            count = drive.run(n - done, position[done:], velocity[done:], raw[done:])
            grasp = drive.grasp
            angle = position[done:done + count] - drive.start if grasp.revolute else np.zeros(count)
            chunk = grasp.applied_wrench(raw[done:done + count], angle) + self._sample_noise(count)
            wrench[done:done + count] = chunk
            effort = grasp.effort(chunk)
            index = self.world.index(drive.name)
            self._q[index], self._v[index] = drive.position, drive.velocity
            self._effort[index] = effort[-1] if count else 0.0
            if self._recording == drive.name and count:
                times = (self._steps + np.arange(1, count + 1)) * self.time_step
                self._record.append(np.vstack([times, position[done:done + count],
                                               velocity[done:done + count], effort]))
            self._steps += count
            done += count
            if drive.done:
                self._end_drive(drive)
                self._next_drive()
        if n:
            self._last = wrench[n - 1].copy()
        times = (self._steps - n + np.arange(1, n + 1)) * self.time_step
        return WrenchSamples(times, wrench[:n, :3], wrench[:n, 3:])

    def _sample_noise(self, count: int) -> NDArray[np.float64]:
        """(count, 6) sensor noise plus bias."""
        return self._rng.standard_normal((count, 6)) * self._noise + self._bias

    # ------------------------------------------------------------------ internals

    def _state(self, name: str) -> _JointSim:
        """Runtime data of a joint; SimulationError naming it (and the known joints) if unknown."""
        state = self._joints.get(name)
        if state is None:
            raise SimulationError(f'{self.world.name}: unknown joint {name!r}; known joints: '
                                  f'{", ".join(self.world.names)}')
        return state

    def _validated(self, targets: Mapping[str, float], label: str) -> dict[str, float]:
        """Targets checked against the world: known joints, finite, inside the limits."""
        checked = {}
        known = self.world.names
        for name, value in targets.items():
            if name not in known:
                raise SimulationError(f'{label}: unknown joint {name!r}; known joints: {", ".join(known)}')
            joint = self.world.joint(name)
            target = float(value)
            inside = joint.lower - _LIMIT_SLACK <= target <= joint.upper + _LIMIT_SLACK
            if not (math.isfinite(target) and inside):
                raise SimulationError(f'{label}: {name}: target {value!r} is outside its limits '
                                      f'[{joint.lower:g}, {joint.upper:g}]')
            checked[name] = min(max(target, joint.lower), joint.upper)
        return checked

    def _set_motor(self, state: _JointSim, locked: bool) -> None:
        """Hold the joint with the lock motor, or let it move against its friction at the current position."""
        body, client = state.body.body, state.body.client
        q = float(self._q[self.world.index(state.joint.name)])
        state.locked = locked
        if locked:
            pybullet.setJointMotorControl2(body, state.index, pybullet.POSITION_CONTROL,
                                           targetPosition=q - state.joint.lower, targetVelocity=0.0,
                                           force=self.lock_force, positionGain=1.0, velocityGain=1.0,
                                           physicsClientId=client)
        else:
            clamped = min(max(q, state.joint.lower), state.joint.upper)
            pybullet.setJointMotorControl2(body, state.index, pybullet.VELOCITY_CONTROL, targetVelocity=0.0,
                                           force=float(state.joint.friction_at(clamped)),
                                           physicsClientId=client)

    def _crossed(self, state: _JointSim, q: float) -> None:
        """The driven joint passed a range end: new friction for it, new lock states for its slaves."""
        self._q[self.world.index(state.joint.name)] = q
        self._set_motor(state, state.locked)
        config = self.configuration()
        for slave in state.slaves:
            other = self._joints[slave]
            locked = self.world.is_locked(slave, config)
            if locked != other.locked:
                self._set_motor(other, locked)

    def _next_drive(self) -> None:
        """Start driving the next joint of the plan that is not at its target yet, or finish the plan."""
        plan = self._plan
        while plan is not None and plan.drive is None:
            if not plan.queue and plan.failed and plan.progress and not plan.retried:
                plan.queue = [(name, target) for name, target, _ in plan.failed]
                plan.failed, plan.retried, plan.progress = [], True, False
            if not plan.queue:
                messages = [message for _, _, message in plan.failed if message]
                self._result = MoveResult(not plan.failed, self.configuration(), '; '.join(messages))
                self._plan = None
                return
            name, target = plan.queue.pop(0)
            state = self._joints[name]
            revolute = state.joint.type == 'revolute'
            tolerance = self.tolerances[revolute]
            current = float(self._q[self.world.index(name)])
            if abs(current - target) <= tolerance:
                continue
            speed = plan.max_velocity or self.velocities[revolute]
            limit = self.torque_limit if revolute else self.force_limit
            grasp = state.body.hand.take(state.body.body, state.index, revolute=revolute,
                                         axis_local=np.array(state.joint.axis), moving=state.moving)
            acceleration = min(speed / self.ramp_time, _ACCELERATION_SHARE * limit / grasp.inertia)
            ramp = Ramp(current, target, speed, acceleration)
            plan.drive = Drive(name=name, body=state.body.body, index=state.index, offset=state.joint.lower,
                               hand=state.body.hand, grasp=grasp, ramp=ramp, limit=limit,
                               time_step=self.time_step, bandwidth=self.bandwidth, tolerance=tolerance,
                               edges=state.edges, bounds=(state.joint.lower, state.joint.upper),
                               on_cross=partial(self._crossed, state))

    def _end_drive(self, drive: Drive) -> None:
        """Let go of the part, bring the piece to rest, record the outcome in the plan."""
        state = self._joints[drive.name]
        holder = state.body
        holder.hand.release()
        index = self.world.index(drive.name)
        self._v[index] = 0.0
        self._effort[index] = 0.0
        for name in holder.piece.joints:
            other = self._joints[name]
            q = pybullet.getJointState(holder.body, other.index, physicsClientId=holder.client)[0]
            pybullet.resetJointState(holder.body, other.index, q, 0.0, physicsClientId=holder.client)
            self._q[self.world.index(name)] = q + other.joint.lower
        config = self.configuration()
        for other in self._joints.values():
            self._set_motor(other, self.world.is_locked(other.joint.name, config))
        plan = self._plan
        if plan is None:
            return
        plan.drive = None
        if drive.reached:
            plan.progress = True
        else:
            plan.failed.append((drive.name, drive.ramp.goal, drive.message))


def _check_positive(label: str, value: float) -> None:
    """SimulationError unless value is finite and > 0."""
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise SimulationError(f'{label}: need a finite value > 0, got {value!r}')


def _load_urdf(text: str, client: int) -> int:
    """Load URDF text as a fixed-base body (pybullet reads URDF only from files: a temporary one)."""
    handle, path = tempfile.mkstemp(suffix='.urdf', prefix='jointdep_')
    try:
        with os.fdopen(handle, 'w', encoding='utf-8') as stream:
            stream.write(text)
        return pybullet.loadURDF(path, useFixedBase=True, flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
                                 physicsClientId=client)
    finally:
        os.unlink(path)


def _disconnect(clients: list[int]) -> None:
    """Disconnect physics clients (also run when a Simulation is garbage-collected)."""
    for client in clients:
        if pybullet.isConnected(client):
            pybullet.disconnect(client)
    clients.clear()
