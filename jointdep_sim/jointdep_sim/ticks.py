"""The simulation advanced one joint-state period at a time: how fake_pr2 runs it, and the batch runner too.

fake_pr2 publishes the joint states of a tick when the tick says so, and every wrench sample of it;
the batch runner feeds the same joint states to the same border learning. Motions start only between
ticks (fake_pr2 takes goals under the lock between ticks), so both see the same samples of every
motion. While a motion runs every tick is published (100 Hz); while the robot idles, only every
`idle_every`-th tick after the last motion ended (an idle robot says nothing new, and at ten times
real time 100 Hz of idle joint states would keep a Python subscriber from catching up).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from jointdep_sim.errors import SimulationError
from jointdep_sim.simulation import Simulation, WrenchSamples

__all__ = ['JOINT_STATE_PERIOD', 'QUIET_IDLE_RATE', 'Tick', 'Ticker', 'idle_every']

JOINT_STATE_PERIOD = 0.01   # [s] /joint_states at 100 Hz, as on the PR2
# Joint states of an idle robot in `jointdep explore` and the batch runner [Hz of simulated time].
QUIET_IDLE_RATE = 10.0


def idle_every(idle_rate: float) -> int:
    """Ticks per idle joint state at `idle_rate` [Hz]; SimulationError unless it divides 100 Hz."""
    every = round(1.0 / (idle_rate * JOINT_STATE_PERIOD)) if idle_rate > 0 else 0
    if every < 1 or abs(every * idle_rate * JOINT_STATE_PERIOD - 1.0) > 1e-9:
        raise SimulationError(f'idle joint state rate {idle_rate} Hz: need 100 Hz divided by a whole number')
    return every


@dataclass(frozen=True, eq=False)
class Tick:
    """One joint-state period: the joint states at its end and the wrist wrench of each of its physics steps."""

    t: float
    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    effort: NDArray[np.float64]
    wrench: WrenchSamples
    publish: bool


class Ticker:
    """Steps `simulation` by whole joint-state periods."""

    def __init__(self, simulation: Simulation, *, period: float = JOINT_STATE_PERIOD, idle_every: int = 1) -> None:
        steps = round(period / simulation.time_step)
        if steps < 1 or abs(steps * simulation.time_step - period) > 1e-9:
            raise SimulationError(f'joint state period {period} s is not a whole number of physics steps of '
                                  f'{simulation.time_step} s')
        if isinstance(idle_every, bool) or not isinstance(idle_every, int) or idle_every < 1:
            raise SimulationError(f'idle_every: need an integer >= 1, got {idle_every!r}')
        self.simulation = simulation
        self.period = period
        self.steps = steps
        self.idle_every = idle_every
        self._idle = 0

    def tick(self) -> Tick:
        """Advance one period; the joint states are those after its last step."""
        moving = self.simulation.moving
        samples = self.simulation.step(self.steps)
        position, velocity, effort = self.simulation.joint_states()
        self._idle = 0 if moving else self._idle + 1
        publish = self._idle % self.idle_every == 0
        return Tick(float(samples.t[-1]), position, velocity, effort, samples, publish)
