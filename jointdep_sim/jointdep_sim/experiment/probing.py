"""The core probe (jointdep_core.probe) carried out on the simulation in-process, one joint-state period at a time.

What the probe sees is exactly what oracle_node's probe backend sees from fake_pr2: the joint states
of every published tick (position, velocity and effort, the wrench projected on the driven joint).
The guard stops the push between ticks, as a MoveJoints client cancelling its goal would.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from jointdep_core.explorer import MotionOutcome
from jointdep_core.probe import (Felt, ProbeDecision, ProbeFailure, ProbePlan, ProbeSettings, Push, Return, Settle,
                                 Settled, Stillness, plan_probe, probe_program)

from jointdep_sim.errors import SimulationError
from jointdep_sim.experiment.errors import ExperimentError
from jointdep_sim.simulation import Simulation
from jointdep_sim.ticks import Tick

__all__ = ['probe_simulation']


def probe_simulation(simulation: Simulation, joint: str, tick: Callable[[], Tick],
                     settings: ProbeSettings | None = None) -> ProbeDecision | ProbeFailure:
    """Probe `joint` where it is now, advancing time with `tick` (a Ticker's, or a driver's that also learns)."""
    world = simulation.world
    plan = plan_probe(world.joint(joint), simulation.configuration()[joint], settings)
    index = world.index(joint)
    program = probe_program(plan)
    answer: object = None
    while True:
        try:
            command = program.send(answer)
        except StopIteration as stop:
            result: ProbeDecision | ProbeFailure = stop.value
            return result
        if isinstance(command, Push):
            answer = _motion(simulation, index, command.plan.target, command.plan.speed,
                             command.plan.settings.motion_timeout, tick, command.plan)
        elif isinstance(command, Return):
            answer = _motion(simulation, index, command.target, command.speed, command.timeout, tick, None)
        elif isinstance(command, Settle):
            answer = _settle(simulation, index, command, tick)
        else:
            raise ExperimentError(f'unknown probe command {command!r}')


def _motion(simulation: Simulation, index: int, target: float, speed: float, timeout: float,
            tick: Callable[[], Tick], guard: ProbePlan | None) -> Felt:
    """Drive the joint to `target`, sampling every published tick; stop when `guard` trips or after `timeout`."""
    name = simulation.world.names[index]
    started = simulation.time
    empty = np.zeros(0)
    try:
        simulation.begin_move({name: target}, max_velocity=speed)
    except SimulationError as exc:
        final = simulation.configuration()[name]
        return Felt(MotionOutcome.REJECTED_LIMITS, False, empty, empty, empty, final, started, started, str(exc))
    t: list[float] = []
    position: list[float] = []
    effort: list[float] = []
    guarded = timed_out = False
    while simulation.moving:
        if simulation.time - started >= timeout:
            simulation.cancel_move(f'not finished within {timeout:g} s')
            timed_out = True
            break
        sample = tick()
        if not sample.publish:
            continue
        t.append(sample.t)
        position.append(float(sample.position[index]))
        effort.append(float(sample.effort[index]))
        if guard is not None and simulation.moving and guard.trips(position[-1], effort[-1]):
            simulation.cancel_move('stopped by the probe: force limit reached')
            guarded = True
    result = simulation.result
    if result is None:
        raise ExperimentError('the simulation ended a probe motion without a result')
    if timed_out:
        outcome = MotionOutcome.TIMED_OUT
    elif guarded:
        outcome = MotionOutcome.CANCELLED
    else:
        outcome = MotionOutcome.REACHED if result.reached else MotionOutcome.BLOCKED
    return Felt(outcome, guarded, np.array(t), np.array(position), np.array(effort), result.configuration[name],
                started, simulation.time, result.message)


def _settle(simulation: Simulation, index: int, command: Settle, tick: Callable[[], Tick]) -> Settled:
    """Tick until the joint has been still for `command.seconds` (None after `command.timeout`)."""
    still = Stillness(command.seconds)
    started = simulation.time
    while simulation.time - started < command.timeout:
        sample = tick()
        if sample.publish and still.add(sample.t, float(sample.velocity[index])):
            return Settled(float(sample.position[index]), sample.t)
    return Settled(None, simulation.time)
