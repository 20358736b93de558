"""Borders learned from simulated motions that start and stop mid-range: the detents' edges, also at a limit,
and few of the places where the arm's controller ramped its speed and settled."""

from __future__ import annotations

import numpy as np
from jointdep_core.changepoint.stream import BorderLearning
from jointdep_core.world_types import FeedbackRange, Joint, World

from jointdep_sim.simulation import Simulation
from jointdep_sim.ticks import QUIET_IDLE_RATE, Ticker, idle_every

DETENT = (1.27, 1.83)                     # bolt: mid-range [rad]
SLIDER_WINDOW = (0.105, 0.125)            # slider: its last 2 cm [m]
MOTIONS = (('bolt', 1.2), ('bolt', 0.5), ('bolt', 3.0), ('bolt', 2.2), ('bolt', 0.0), ('slider', 0.125),
           ('slider', 0.0))


def _borders(bolt_feedback: tuple[FeedbackRange, ...]) -> dict[str, list[float]]:
    """Upper edges of the bins with border probability > 0.5 of each joint after MOTIONS."""
    bolt = Joint('bolt', 'revolute', 0.0, 3.1416, (0.8, 0.0, 0.75), (0.0, 0.0, 1.0), 'box', None, 0.2, bolt_feedback)
    slider = Joint('slider', 'prismatic', 0.0, 0.125, (0.8, 0.2, 0.75), (-1.0, 0.0, 0.0), 'box', None, 3.0,
                   (FeedbackRange(*SLIDER_WINDOW, 10.0),))
    world = World('board', (bolt, slider), ())
    learning = BorderLearning(world.joints)
    segmentations = {}
    with Simulation(world, seed=1) as sim:
        ticker = Ticker(sim, idle_every=idle_every(QUIET_IDLE_RATE))
        for count, (joint, target) in enumerate(MOTIONS):
            sim.begin_move({joint: target})
            done = sum(1 for j, _ in MOTIONS[:count + 1] if j == joint)
            for _ in range(100_000):
                tick = ticker.tick()
                if tick.publish:
                    for motion in learning.add(tick.t, tick.position, tick.velocity, tick.effort):
                        if motion.learned:
                            segmentations[motion.joint] = motion.segmentation
                if not sim.moving and learning.motions[joint] >= done:
                    break
            assert learning.motions[joint] == done, f'motion {count} of {joint} was not counted'
    return {name: [s.lower + (q + 1) * s.bin_width for q in np.flatnonzero(s.border_probability > 0.5)]
            for name, s in segmentations.items()}


def _near(value: float, edges: tuple[float, float], tolerance: float) -> bool:
    return min(abs(value - edge) for edge in edges) <= tolerance


def test_motions_across_a_detent_find_its_edges_and_a_window_at_a_limit_is_found_too() -> None:
    borders = _borders((FeedbackRange(*DETENT, 0.7),))
    bolt, slider = borders['bolt'], borders['slider']
    assert any(abs(b - DETENT[0]) < np.radians(3.0) for b in bolt), bolt
    assert any(abs(b - DETENT[1]) < np.radians(3.0) for b in bolt), bolt
    assert sum(not _near(b, DETENT, np.radians(3.0)) for b in bolt) <= 4, bolt      # eleven at half the speed
    assert slider and all(abs(b - SLIDER_WINDOW[0]) < 0.011 for b in slider), slider


def test_motions_that_start_and_stop_mid_range_leave_few_false_borders() -> None:
    assert len(_borders(())['bolt']) <= 4        # with half the median speed as the steady limit: eleven
