"""Benchmark: one MaxCE decision (every candidate x every queried joint), adding an observation, belief memory."""

from __future__ import annotations

import statistics
import time
import tracemalloc

import numpy as np

from jointdep_core.allocator import keep_freed_memory
from jointdep_core.belief import Belief
from jointdep_core.observations import Observation
from jointdep_core.strategies import choose_action
from jointdep_core.world import World, random_environment

RUNS = 20
CANDIDATES = 4000
COUNTS = (30, 100, 300)


def filled_belief(world: World, observations: int, rng: np.random.Generator, max_masters: int = 2) -> Belief:
    """A belief holding `observations` answers of the world's ground truth at random configurations."""
    belief = Belief(world, max_masters=max_masters)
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


def belief_megabytes(world: World, observations: int, max_masters: int) -> float:
    """Peak memory [MB] of building a belief and adding `observations` (what it keeps, plus temporaries)."""
    tracemalloc.start()
    filled_belief(world, observations, np.random.default_rng(0), max_masters)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 1e6


def main() -> None:
    """Print decision time, add-observation cost and memory, for the paper's model and for master pairs."""
    keep_freed_memory()     # as maxce_node and the experiment's workers do
    header = f'{"joints":>7} {"masters":>8} | ' + ' | '.join(f'{m:>4} obs' for m in COUNTS)
    decisions, additions, memory = [], [], []
    for objects in (3, 6):
        world = random_environment(0, objects=objects)
        for max_masters in (1, 2):
            decision_row, add_row, memory_row = [], [], []
            for observations in COUNTS:
                rng = np.random.default_rng(observations)
                belief = filled_belief(world, observations, rng, max_masters)
                current = {name: 0.0 for name in world.names}
                decision_row.append(median_ms(lambda: choose_action(belief, current, strategy='maxce', rng=rng,
                                                                    candidates=CANDIDATES), RUNS))
                probe = belief.observations[-1]
                add_row.append(median_ms(lambda: belief.copy().add(probe), 50)
                               - median_ms(lambda: belief.copy(), 50))
                memory_row.append(belief_megabytes(world, observations, max_masters))
            label = f'{len(world.names):>7} {max_masters:>8} | '
            decisions.append(label + ' | '.join(f'{t:8.1f}' for t in decision_row))
            additions.append(label + ' | '.join(f'{t:8.2f}' for t in add_row))
            memory.append(label + ' | '.join(f'{m:8.2f}' for m in memory_row))
    print(f'one MaxCE decision, {CANDIDATES} candidates x every joint as query, median of {RUNS} runs [ms]')
    print(header, *decisions, sep='\n')
    print('target: <= 25 ms for 6 joints, max_masters 2, 30 observations')
    print('\nadding one observation to a belief already holding that many, median of 50 [ms]')
    print(header, *additions, sep='\n')
    print('target: <= 2 ms')
    print('\npeak memory of building the belief and adding the observations [MB]')
    print(header, *memory, sep='\n')
    print('target: <= 100 MB for 12 joints, max_masters 2')


if __name__ == '__main__':
    main()
