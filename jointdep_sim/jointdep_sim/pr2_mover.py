"""The arm mover without ROS: moves a Pr2World's furniture through its arm, feeling it only through the robot.

The same pieces the arm_mover node uses (jointdep_core.kinematics: Proprioception, ArmPlanner,
MotionWatch), driven directly: the robot's joint positions and the F/T samples go in, trajectories
come out. Nothing here reads the simulator's ground truth. Used by the tests and the benchmark.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from jointdep_core.belief import Belief
from jointdep_core.changepoint.stream import BorderLearning
from jointdep_core.explorer import (drive,
    Chosen, Decide, Explorer, Learn, MotionOutcome, Move, MoveResult, Query, QueryResult, Record,
)
from jointdep_core.kinematics import (
    ArmPlanner, ArmStatus, FurnitureChain, KinematicsError, MotionWatch, Proprioception, RobotModel,
)
from jointdep_core.world_types import World
from numpy.typing import NDArray

from jointdep_sim.errors import SimulationError
from jointdep_sim.pr2_robot import Pr2World

__all__ = ['Felt', 'Pr2Driver', 'Pr2Mover']

_SENSE_STEPS = 10     # proprioception runs every this many physics steps (100 Hz, like /joint_states)
# after every motion the arm is held, then again this many times, this far apart [s] (as arm_mover does): each
# hold takes the pose the arm has yielded to and drops what the controller integrated against the furniture
_RELEASE_HOLDS = 3
_RELEASE_PERIOD = 0.05
_MAX_SETTLE = 1000    # felt states a motion's borders must be learned within (10 s)


@dataclass(frozen=True, eq=False)
class Felt:
    """One motion as the robot felt it: times [s], chain positions and efforts per F/T sample, and the outcome."""

    status: ArmStatus
    message: str
    names: tuple[str, ...]
    t: NDArray[np.float64]             # (n,)
    position: NDArray[np.float64]      # (n, joints), interpolated between proprioception updates
    effort: NDArray[np.float64]        # (n, joints)

    def achieved(self) -> dict[str, float]:
        """The chain positions at the end."""
        return dict(zip(self.names, self.position[-1].tolist())) if len(self.t) else {}

    def velocity(self, joint: str) -> NDArray[np.float64]:
        """Velocity of a chain joint from the felt positions [m/s | rad/s]."""
        column = self.position[:, self.names.index(joint)]
        return np.gradient(column, self.t) if len(self.t) > 1 else np.zeros(len(self.t))


class Pr2Mover:
    """Moves furniture joints of a Pr2World with its arm; positions and efforts by proprioception only."""

    def __init__(self, sim: Pr2World, *, force_limit: float = 40.0, torque_limit: float = 4.0,
                 linear_velocity: float = 0.15, angular_velocity: float = 1.5,
                 start: Mapping[str, float] | None = None) -> None:
        self.sim = sim
        self.sense = Proprioception(RobotModel(sim.robot_description), FurnitureChain(sim.world))
        self.sense.calibrate(sim.robot_positions(), start)
        self.planner = ArmPlanner(self.sense)
        self.limits = (float(force_limit), float(torque_limit))
        self.velocities = (float(linear_velocity), float(angular_velocity))
        self.revolute = dict(zip(self.sense.names, self.sense.chain.revolute))

    def felt(self) -> dict[str, float]:
        """The chain positions the robot feels now."""
        return self.sense.positions(self.sim.robot_positions())[0]

    def move(self, targets: Mapping[str, float], *, max_velocity: float | None = None, timeout: float = 60.0,
             observer: Callable[[dict[str, float]], None] | None = None,
             on_state: Callable[[float, dict[str, float], dict[str, float]], None] | None = None) -> Felt:
        """Drive the chain joints to `targets`; the motion as felt, ending reached, blocked or timed out.

        `observer` gets the felt chain positions at every proprioception update (100 Hz), `on_state`
        the time, those positions and the mean efforts of the update's F/T samples. Raises
        KinematicsError for a joint the grasp cannot move or a target outside the limits.
        """
        robot = self.sim.robot_positions()
        now = self.felt()
        linear, angular = self.velocities if max_velocity is None else (max_velocity, max_velocity)
        trajectory = self.planner.plan(robot, now, targets, linear_velocity=linear, angular_velocity=angular)
        watch = MotionWatch(trajectory, revolute=self.revolute, force_limit=self.limits[0],
                            torque_limit=self.limits[1])
        self.sim.follow(trajectory.joints, trajectory.times[1:].tolist(), trajectory.positions[1:].tolist())
        begin = self.sim.time
        times: list[NDArray[np.float64]] = []
        positions: list[NDArray[np.float64]] = []
        efforts: list[NDArray[np.float64]] = []
        previous = np.array([now[name] for name in self.sense.names])
        while watch.status is ArmStatus.MOVING:
            samples = self.sim.step(_SENSE_STEPS)
            felt, _, projector = self.sense.feel(self.sim.robot_positions())
            if observer is not None:
                observer(felt)
            current = np.array([felt[name] for name in self.sense.names])
            effort = projector.efforts(samples.force, samples.torque)
            share = np.arange(1, len(samples) + 1)[:, None] / len(samples)
            times.append(samples.t)
            positions.append(previous + share * (current - previous))
            efforts.append(effort)
            previous = current
            mean = dict(zip(self.sense.names, effort.mean(axis=0).tolist()))
            if on_state is not None:
                on_state(self.sim.time, felt, mean)
            watch.update(self.sim.time - begin, felt, mean)
            if watch.status is ArmStatus.MOVING and self.sim.time - begin > timeout:
                watch.status, watch.message = ArmStatus.TIMED_OUT, f'no outcome after {timeout:g} s'
        self.release(trajectory.joints, on_state)
        width = len(self.sense.names)
        return Felt(watch.status, watch.message, self.sense.names,
                    np.concatenate(times) if times else np.zeros(0),
                    np.vstack(positions) if positions else np.zeros((0, width)),
                    np.vstack(efforts) if efforts else np.zeros((0, width)))

    def release(self, joints: Sequence[str],
                on_state: Callable[[float, dict[str, float], dict[str, float]], None] | None = None) -> None:
        """Stop pushing and keep no push in the grasp: hold where the arm is, then again where it has yielded to."""
        self.sim.follow(joints, [], [])
        for _ in range(_RELEASE_HOLDS):
            self.idle(_RELEASE_PERIOD, on_state)
            self.sim.follow(joints, [], [])
        self.idle(_SENSE_STEPS * self.sim.time_step, on_state)

    def idle(self, seconds: float,
             on_state: Callable[[float, dict[str, float], dict[str, float]], None] | None = None) -> None:
        """Let `seconds` pass with the arm holding, feeling the furniture at every update."""
        for _ in range(max(1, round(seconds / (_SENSE_STEPS * self.sim.time_step)))):
            samples = self.sim.step(_SENSE_STEPS)
            felt, _, projector = self.sense.feel(self.sim.robot_positions())
            if on_state is not None:
                effort = projector.efforts(samples.force, samples.torque).mean(axis=0)
                on_state(self.sim.time, felt, dict(zip(self.sense.names, effort.tolist())))

    def sweep(self, joint: str) -> tuple[Felt, Felt]:
        """Lower limit, then up to the upper limit and back down: the two felt legs."""
        lower, upper = self.sense.chain.limits(joint)
        self.move({joint: lower})
        return self.move({joint: upper}), self.move({joint: lower})


class Pr2Driver:
    """Runs a core Explorer's program on a Pr2World through its arm, as the graph does with robot pr2.

    Motions are Pr2Mover's (outcomes as arm_mover's); the borders are learned from the felt states
    (positions by forward kinematics, efforts from the projected wrist wrench) exactly as cpd_node
    does in effort mode; a query is answered by the simulator's locking truth (the sim oracle) at
    the felt configuration. The furniture's true configuration is never read.
    """

    def __init__(self, world: World, mover: Pr2Mover, belief: Belief, *,
                 on_record: Callable[[Record, Belief], None] | None = None) -> None:
        self.world = world
        self.mover = mover
        self.belief = belief
        self.learning = BorderLearning(world.joints) if belief.use_changepoints else None
        self._on_record = on_record
        self._before: dict[str, int] = {}
        self._last: tuple[float, NDArray[np.float64]] | None = None
        self.configuration = {joint.name: joint.lower for joint in world.joints}
        self.configuration.update(mover.felt())

    def run(self, explorer: Explorer) -> None:
        """Carry out the whole program."""
        drive(explorer.program(dict(self.configuration)), self.execute)

    def execute(self, command: object) -> object:
        """One command's answer (see jointdep_core.explorer)."""
        if isinstance(command, Move):
            return self._move(command)
        if isinstance(command, Learn):
            return self._learn(command)
        if isinstance(command, Query):
            return QueryResult(self.mover.sim.locked(command.joint), dict(self.configuration))
        if isinstance(command, Decide):
            return self.belief
        if isinstance(command, Chosen):
            return None
        if isinstance(command, Record):
            self.belief.extend(command.observations)
            if self._on_record is not None:
                self._on_record(command, self.belief)
            return None
        raise SimulationError(f'unknown explorer command {command!r}')

    def _state(self, t: float, felt: dict[str, float], effort: dict[str, float]) -> None:
        """One felt state: the configuration, and a sample for the border learning (world order)."""
        self.configuration.update(felt)
        names = self.world.names
        position = np.array([self.configuration[name] for name in names])
        velocity = np.zeros(len(names))
        if self._last is not None and t > self._last[0]:
            velocity = (position - self._last[1]) / (t - self._last[0])
        self._last = (t, position)
        if self.learning is not None:
            force = [effort.get(name, 0.0) for name in names]
            for learned in self.learning.add(t, position.tolist(), velocity.tolist(), force):
                if learned.learned:
                    self.belief.set_segmentation(learned.segmentation)

    def _move(self, command: Move) -> MoveResult:
        if self.learning is not None:
            self._before = dict(self.learning.motions)
        try:
            felt = self.mover.move(command.targets, on_state=self._state)
        except KinematicsError as exc:
            return MoveResult(MotionOutcome.REJECTED_LIMITS, dict(self.configuration), str(exc))
        outcome = {ArmStatus.REACHED: MotionOutcome.REACHED, ArmStatus.BLOCKED: MotionOutcome.BLOCKED}.get(
            felt.status, MotionOutcome.TIMED_OUT)
        return MoveResult(outcome, dict(self.configuration), felt.message)

    def _learn(self, command: Learn) -> None:
        if self.learning is None:
            return None
        for _ in range(_MAX_SETTLE):
            if all(self.learning.motions[j] > self._before.get(j, 0) for j in command.joints):
                return None
            self.mover.idle(_SENSE_STEPS * self.mover.sim.time_step, self._state)
        raise SimulationError(f'no finished motion of {", ".join(command.joints)} within {_MAX_SETTLE} states')
