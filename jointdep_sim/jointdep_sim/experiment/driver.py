"""The batch runner's driver of the core Explorer: its commands carried out on the simulation in-process.

It owns the belief (as belief_node does in the graph) and the border learning (as cpd_node does),
fed with the simulation's joint states one tick at a time, exactly as fake_pr2 publishes them.
A query is answered by the simulator's ground truth or by the probe (probing.py, the same program as
oracle_node's probe backend, its motions fed to the border learning like every other motion), then
flipped with the oracle settings' answer noise from a generator of its own.
"""

from __future__ import annotations

from collections.abc import Callable
import time

import numpy as np
from jointdep_core.belief import Belief
from jointdep_core.changepoint.stream import BorderLearning
from jointdep_core.explorer import (Chosen, Decide, Explorer, Learn, Move, MotionOutcome, MoveResult, Query,
                                    QueryResult, Record)
from jointdep_core.probe import ProbeDecision, ProbeFailure, ProbeSettings
from jointdep_core.world_types import World

from jointdep_sim.errors import SimulationError
from jointdep_sim.experiment.configuration import OracleKind, OracleSettings
from jointdep_sim.experiment.errors import ExperimentError
from jointdep_sim.experiment.probing import probe_simulation
from jointdep_sim.simulation import Simulation
from jointdep_sim.ticks import QUIET_IDLE_RATE, Tick, Ticker, idle_every

__all__ = ['MAX_SETTLE_TICKS', 'SimulationDriver']

MAX_SETTLE_TICKS = 1000       # a motion's borders must be learned within 10 s of simulated time


class SimulationDriver:
    """Runs an Explorer's program against one Simulation; `on_record` sees every Record after it is applied.

    `oracle` says who answers queries and how often an answer is flipped (drawn from `noise`, which
    must be given when answer_noise > 0); `probes` collects every probe's decision or failure.
    """

    def __init__(self, world: World, simulation: Simulation, belief: Belief, *,
                 on_record: Callable[[Record, Belief], None] | None = None,
                 oracle: OracleSettings | None = None, noise: np.random.Generator | None = None,
                 probe_settings: ProbeSettings | None = None) -> None:
        self.world = world
        self.simulation = simulation
        self.belief = belief
        self.ticker = Ticker(simulation, idle_every=idle_every(QUIET_IDLE_RATE))
        self.learning = BorderLearning(world.joints) if belief.use_changepoints else None
        self._on_record = on_record
        self._before: dict[str, int] = {}
        self.seconds = {'inference': 0.0, 'simulation': 0.0}
        self.oracle = oracle if oracle is not None else OracleSettings()
        if self.oracle.answer_noise > 0.0 and noise is None:
            raise ExperimentError('answer noise needs a random generator (noise=)')
        self._noise = noise
        self._probe_settings = probe_settings
        self.probes: list[ProbeDecision | ProbeFailure] = []

    def run(self, explorer: Explorer) -> None:
        """Carry out the whole program; `seconds` gets the wall time of choosing (inference) and of the rest."""
        program = explorer.program(self.simulation.configuration())
        answer: object = None
        while True:
            started = time.perf_counter()
            try:
                command = program.send(answer)
            except StopIteration:
                return
            finally:
                self.seconds['inference'] += time.perf_counter() - started
            started = time.perf_counter()
            answer = self.execute(command)
            self.seconds['simulation'] += time.perf_counter() - started

    def execute(self, command: object) -> object:
        """One command's answer (see jointdep_core.explorer)."""
        if isinstance(command, Move):
            return self._move(command)
        if isinstance(command, Learn):
            return self._learn(command)
        if isinstance(command, Query):
            return self._query(command)
        if isinstance(command, Decide):
            return self.belief
        if isinstance(command, Chosen):
            return None
        if isinstance(command, Record):
            self.belief.extend(command.observations)
            if self._on_record is not None:
                self._on_record(command, self.belief)
            return None
        raise ExperimentError(f'unknown explorer command {command!r}')

    def _move(self, command: Move) -> MoveResult:
        if self.learning is not None:
            self._before = dict(self.learning.motions)
        try:
            self.simulation.begin_move(command.targets)
        except SimulationError as exc:
            return MoveResult(MotionOutcome.REJECTED_LIMITS, self.simulation.configuration(), str(exc))
        while self.simulation.moving:
            self._tick()
        result = self.simulation.result
        if result is None:
            raise ExperimentError('the simulation ended a motion without a result')
        outcome = MotionOutcome.REACHED if result.reached else MotionOutcome.BLOCKED
        return MoveResult(outcome, result.configuration, result.message)

    def _query(self, command: Query) -> QueryResult | None:
        """The oracle's answer (None: the probe could not finish), flipped with the answer noise."""
        if self.oracle.kind is OracleKind.PROBE:
            outcome = probe_simulation(self.simulation, command.joint, self._tick, self._probe_settings)
            self.probes.append(outcome)
            if not isinstance(outcome, ProbeDecision):
                return None
            locked, p_wrong = outcome.locked, outcome.p_wrong
        else:
            locked, p_wrong = self.simulation.locked(command.joint), 0.0
        if self._noise is not None and self.oracle.answer_noise > 0.0:
            if self._noise.random() < self.oracle.answer_noise:
                locked = not locked
            p_wrong = self.oracle.reported(p_wrong)
        return QueryResult(locked, self.simulation.configuration(), p_wrong)

    def _learn(self, command: Learn) -> None:
        if self.learning is None:
            return None
        for _ in range(MAX_SETTLE_TICKS):
            if all(self.learning.motions[j] > self._before.get(j, 0) for j in command.joints):
                return None
            self._tick()
        raise ExperimentError(f'no finished motion of {", ".join(command.joints)} within {MAX_SETTLE_TICKS} ticks')

    def _tick(self) -> Tick:
        tick = self.ticker.tick()
        if self.learning is None or not tick.publish:
            return tick
        for learned in self.learning.add(tick.t, tick.position, tick.velocity, tick.effort):
            if learned.learned:
                self.belief.set_segmentation(learned.segmentation)
        return tick
