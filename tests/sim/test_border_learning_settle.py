"""Borders learned from simulated motions that start and stop mid-range: only the detent's edges, never the
places where the arm's controller settled after a speed ramp."""

from __future__ import annotations

import numpy as np
from jointdep_core.changepoint.stream import BorderLearning
from jointdep_core.world_types import FeedbackRange, Joint, World

from jointdep_sim.simulation import Simulation
from jointdep_sim.ticks import QUIET_IDLE_RATE, Ticker, idle_every

DETENT = (1.27, 1.83)
TARGETS = (1.2, 0.5, 3.0, 2.2, 0.0)     # every motion starts or ends away from a limit, four cross the detent


def _borders(feedback: tuple[FeedbackRange, ...]) -> list[float]:
    """Upper edges [rad] of the bins with border probability > 0.5 after the motions to TARGETS."""
    bolt = Joint('bolt', 'revolute', 0.0, 3.1416, (0.8, 0.0, 0.75), (0.0, 0.0, 1.0), 'box', None, 0.2, feedback)
    world = World('board', (bolt,), ())
    learning = BorderLearning(world.joints)
    segmentation = None
    with Simulation(world, seed=1) as sim:
        ticker = Ticker(sim, idle_every=idle_every(QUIET_IDLE_RATE))
        for target in TARGETS:
            sim.begin_move({'bolt': target})
            for _ in range(100_000):
                tick = ticker.tick()
                if tick.publish:
                    segmentation = next((m.segmentation for m in learning.add(tick.t, tick.position, tick.velocity,
                                                                               tick.effort) if m.learned),
                                        segmentation)
                if not sim.moving and learning.motions['bolt'] > TARGETS.index(target):
                    break
    assert segmentation is not None and learning.motions['bolt'] == len(TARGETS)
    width = segmentation.bin_width
    return [segmentation.lower + (q + 1) * width for q in np.flatnonzero(segmentation.border_probability > 0.5)]


def test_motions_without_a_detent_leave_no_border() -> None:
    assert _borders(()) == []


def test_motions_across_a_detent_find_its_two_edges_and_nothing_else() -> None:
    borders = _borders((FeedbackRange(*DETENT, 0.7),))
    assert borders, 'no border learned'
    assert all(min(abs(b - edge) for edge in DETENT) < np.radians(3.0) for b in borders), borders
    assert any(abs(b - DETENT[0]) < np.radians(3.0) for b in borders)
    assert any(abs(b - DETENT[1]) < np.radians(3.0) for b in borders)
