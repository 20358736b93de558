"""Benchmark: one MaxCE decision (every candidate x every queried joint) and the cost of adding an observation."""

from __future__ import annotations

import statistics
import time

import numpy as np

from jointdep_core.belief import Belief
from jointdep_core.observations import Observation
from jointdep_core.strategies import choose_action
from jointdep_core.world import World, random_environment

RUNS = 20
CANDIDATES = 4000


def filled_belief(world: World, observations: int, rng: np.random.Generator) -> Belief:
    """A belief holding `observations` answers of the world's ground truth at random configurations."""
    belief = Belief(world)
    for step in range(observations):
        config = {joint.name: float(rng.uniform(joint.lower, joint.upper)) for joint in world.joints}
        joint = world.names[int(rng.integers(len(world.names)))]
        belief.add(Observation(step, joint, world.is_locked(joint, config), config, 'bench'))
    return belief


def median_ms(call: object, runs: int) -> float:
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        call()  # type: ignore[operator]
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def main() -> None:
    """Print the decision-time table and the add-observation cost."""
    counts = (30, 100, 300)
    header = f'{"joints":>7} | ' + ' | '.join(f'{m:>4} obs' for m in counts)
    decisions, additions = [], []
    for objects in (3, 6, 12):
        world = random_environment(0, objects=objects)
        decision_row, add_row = [], []
        for observations in counts:
            rng = np.random.default_rng(observations)
            belief = filled_belief(world, observations, rng)
            current = {name: 0.0 for name in world.names}
            decision_row.append(median_ms(lambda: choose_action(belief, current, strategy='maxce', rng=rng,
                                                                candidates=CANDIDATES), RUNS))
            probe = belief.observations[-1]
            add_row.append(1e3 * median_ms(lambda: belief.add(probe), 100))
        decisions.append(f'{len(world.names):>7} | ' + ' | '.join(f'{t:8.1f}' for t in decision_row))
        additions.append(f'{len(world.names):>7} | ' + ' | '.join(f'{t:8.1f}' for t in add_row))
    print(f'one MaxCE decision, {CANDIDATES} candidates x every joint as query, median of {RUNS} runs [ms]')
    print(header, *decisions, sep='\n')
    print('target: <= 50 ms for 6 joints, 30 observations')
    print('\nadding one observation to a belief already holding that many, median of 100 [us]')
    print(header, *additions, sep='\n')


if __name__ == '__main__':
    main()
