"""The arm's joint-space controller: drives one grasped joint along a ramp with an effort limit, step by step.

A PID on the furniture joint's position (gains from the driven inertia: a triple pole at
`bandwidth`, integral anti-windup while saturated) plus the reference acceleration times that
inertia (the arm knows its own dynamics and the part's kinematics, not the friction) commands an
effort, clipped to the arm's limit, that pushes the gripper: a torque about the joint axis or a
force along it. The part moves only through the grasp constraint, whose reaction is what gets
measured (the command itself is never reported). A joint that does not
follow (locked, or against a limit) saturates the controller; after `STALL_TIME` of saturation
with the reference `STALL_FACTOR` tolerances away the motion ends as failed.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from collections.abc import Callable, Sequence

import numpy as np
import pybullet
from numpy.typing import NDArray

from jointdep_sim.hand import Grasp, Hand
from jointdep_sim.trajectory import Ramp

__all__ = ['Drive']

STALL_TIME = 0.15      # saturated this long far from the reference: the joint is blocked [s]
STALL_FACTOR = 5.0     # "far" in tolerances
SETTLE_TIME = 0.5      # after the ramp, time allowed to come within tolerance [s]


class Drive:
    """One motion of one joint; `run` advances it and fills the caller's sample buffers."""

    def __init__(self, *, name: str, body: int, index: int, offset: float, hand: Hand, grasp: Grasp,
                 ramp: Ramp, limit: float, time_step: float, bandwidth: float, tolerance: float,
                 edges: Sequence[float], bounds: tuple[float, float],
                 on_cross: Callable[[float], None]) -> None:
        self.name = name
        self.body = body
        self.index = index
        self.offset = offset
        self.hand = hand
        self.grasp = grasp
        self.ramp = ramp
        self.limit = limit
        self.time_step = time_step
        self.tolerance = tolerance
        self.edges = list(edges)
        self.bounds = bounds
        self.on_cross = on_cross
        inertia = grasp.inertia
        self.inertia = inertia
        self.gains = (3.0 * inertia * bandwidth ** 2, 3.0 * inertia * bandwidth, inertia * bandwidth ** 3)
        self.start = ramp.start
        self.position = ramp.start
        self.velocity = 0.0
        self.integral = 0.0
        self.elapsed = 0.0
        self.stalled = 0.0
        self.done = False
        self.reached = False
        self.message = ''
        # which interval between the edges holds q (an edge itself counts as its own interval)
        self.key = bisect_left(self.edges, ramp.start) + bisect_right(self.edges, ramp.start)

    def run(self, n: int, position: NDArray[np.float64], velocity: NDArray[np.float64],
            raw: NDArray[np.float64]) -> int:
        """Advance up to n steps (fewer if the motion ends) writing q, qdot and raw readings; returns the count."""
        client = self.hand.client
        hand, body, index, offset = self.hand.body, self.body, self.index, self.offset
        constraint = self.grasp.constraint
        ax, ay, az = self.grasp.axis.tolist()
        cx, cy, cz = self.grasp.centre.tolist()
        revolute = self.grasp.revolute
        kp, kd, ki = self.gains
        inertia, dt, limit, start = self.inertia, self.time_step, self.limit, self.start
        lower, upper = self.bounds
        edges = self.edges
        far = STALL_FACTOR * self.tolerance
        end_time = self.ramp.duration
        reference_at = self.ramp.at
        step = pybullet.stepSimulation
        joint_state = pybullet.getJointState
        constraint_state = pybullet.getConstraintState
        torque = pybullet.applyExternalTorque
        push = pybullet.applyExternalForce
        world = pybullet.WORLD_FRAME
        q, v = self.position, self.velocity
        elapsed, integral, stalled, key = self.elapsed, self.integral, self.stalled, self.key
        positions: list[float] = []
        velocities: list[float] = []
        readings: list[tuple[float, ...]] = []
        effort = 0.0
        while len(positions) < n and not self.done:
            reference, speed, acceleration = reference_at(elapsed)
            error = reference - q
            effort = inertia * acceleration + kp * error + kd * (speed - v) + ki * integral
            saturated = abs(effort) >= limit
            if saturated:
                effort = limit if effort > 0.0 else -limit
            else:
                integral += error * dt
            if revolute:
                torque(hand, -1, (effort * ax, effort * ay, effort * az), world, physicsClientId=client)
            else:
                moved = q - start
                push(hand, -1, (effort * ax, effort * ay, effort * az),
                     (cx + moved * ax, cy + moved * ay, cz + moved * az), world, physicsClientId=client)
            step(physicsClientId=client)
            q, v = joint_state(body, index, physicsClientId=client)[:2]
            q += offset
            positions.append(q)
            velocities.append(v)
            readings.append(constraint_state(constraint, physicsClientId=client))
            elapsed += dt
            if edges:
                clamped = min(max(q, lower), upper)
                crossing = bisect_left(edges, clamped) + bisect_right(edges, clamped)
                if crossing != key:
                    key = crossing
                    self.on_cross(clamped)
            stalled = stalled + dt if saturated and abs(error) > far else 0.0
            if stalled >= STALL_TIME or elapsed >= end_time:
                self.elapsed, self.stalled = elapsed, stalled
                self._check(q, v)
        done = len(positions)
        position[:done] = positions
        velocity[:done] = velocities
        if done:
            raw[:done] = readings
        self.position, self.velocity = q, v
        self.elapsed, self.integral, self.stalled, self.key = elapsed, integral, stalled, key
        return done

    def _check(self, q: float, v: float) -> None:
        """End the motion when it is at its goal, blocked, or out of time to settle."""
        goal = self.ramp.goal
        if self.stalled >= STALL_TIME:
            self._finish(False, f'{self.name} is blocked at {q:.4g} (target {goal:.4g}): the arm pushed '
                                f'with its effort limit {self.limit:.3g} for {self.stalled:.2f} s')
        elif self.elapsed >= self.ramp.duration:
            if abs(q - goal) <= self.tolerance and abs(v) <= 10.0 * self.tolerance:
                self._finish(True, '')
            elif self.elapsed >= self.ramp.duration + SETTLE_TIME:
                self._finish(False, f'{self.name} stopped at {q:.4g}, not within {self.tolerance:.3g} of '
                                    f'its target {goal:.4g}')

    def _finish(self, reached: bool, message: str) -> None:
        """Mark the motion as over."""
        self.done = True
        self.reached = reached
        self.message = message

    def stop(self, message: str) -> None:
        """End the motion now, not reached (a cancel)."""
        self._finish(False, message)
