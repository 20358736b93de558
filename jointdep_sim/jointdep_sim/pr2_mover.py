"""The arm mover without ROS: moves a Pr2World's furniture through its arm, feeling it only through the robot.

The same pieces the arm_mover node uses (jointdep_core.kinematics: Proprioception, ArmPlanner,
MotionWatch), driven directly: the robot's joint positions and the F/T samples go in, trajectories
come out. Nothing here reads the simulator's ground truth. Used by the tests and the benchmark.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from jointdep_core.kinematics import (
    ArmPlanner, ArmStatus, FurnitureChain, MotionWatch, Proprioception, RobotModel,
)
from numpy.typing import NDArray

from jointdep_sim.pr2_robot import Pr2World

__all__ = ['Felt', 'Pr2Mover']

_SENSE_STEPS = 10     # proprioception runs every this many physics steps (100 Hz, like /joint_states)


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
             observer: Callable[[dict[str, float]], None] | None = None) -> Felt:
        """Drive the chain joints to `targets`; the motion as felt, ending reached, blocked or timed out.

        `observer` gets the felt chain positions at every proprioception update (100 Hz). Raises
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
            robot = self.sim.robot_positions()
            felt, _ = self.sense.positions(robot)
            if observer is not None:
                observer(felt)
            current = np.array([felt[name] for name in self.sense.names])
            effort = self.sense.projector(robot, felt).efforts(samples.force, samples.torque)
            share = np.arange(1, len(samples) + 1)[:, None] / len(samples)
            times.append(samples.t)
            positions.append(previous + share * (current - previous))
            efforts.append(effort)
            previous = current
            mean = dict(zip(self.sense.names, effort.mean(axis=0).tolist()))
            watch.update(self.sim.time - begin, felt, mean)
            if watch.status is ArmStatus.MOVING and self.sim.time - begin > timeout:
                watch.status, watch.message = ArmStatus.TIMED_OUT, f'no outcome after {timeout:g} s'
        if watch.status is not ArmStatus.REACHED:
            self.sim.follow(trajectory.joints, [], [])       # hold where the arm is: stop pushing
            self.sim.step(_SENSE_STEPS)
        width = len(self.sense.names)
        return Felt(watch.status, watch.message, self.sense.names,
                    np.concatenate(times) if times else np.zeros(0),
                    np.vstack(positions) if positions else np.zeros((0, width)),
                    np.vstack(efforts) if efforts else np.zeros((0, width)))

    def sweep(self, joint: str) -> tuple[Felt, Felt]:
        """Lower limit, then up to the upper limit and back down: the two felt legs."""
        lower, upper = self.sense.chain.limits(joint)
        self.move({joint: lower})
        return self.move({joint: upper}), self.move({joint: lower})
