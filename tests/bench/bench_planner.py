"""Benchmark: one planning MaxCE decision (maxce-plan) against one-step MaxCE on lockboxes of 10 and 12 joints.

The belief is the one an exploration holds at step 20 and at step 40 (the core loop on the lockbox's ground
truth with its window edges as borders, as tests/bench/bench_lockbox.py runs it), with pairs of masters;
memory is the belief's peak allocation while it is built. Usage: python tests/bench/bench_planner.py [SEEDS]
"""

from __future__ import annotations

import statistics
import sys
import time
import tracemalloc

import numpy as np

from bench_lockbox import known_borders
from jointdep_core.allocator import keep_freed_memory
from jointdep_core.belief import Belief
from jointdep_core.lockbox import LockboxSpec, lockbox
from jointdep_core.observations import Observation, failed_motion_observation, sweep_observation
from jointdep_core.strategies import choose_action

STEPS = (20, 40)


def explored(seed: int, joints: int, steps: int) -> tuple[Belief, dict[str, float]]:
    """The belief and configuration after `steps` planned steps on lockbox (seed, joints)."""
    world = lockbox(LockboxSpec(seed, joints))
    belief = Belief(world, segmentations=known_borders(world))
    config = {joint.name: joint.lower for joint in world.joints}
    belief.extend(sweep_observation(name, not world.is_locked(name, config), config) for name in world.names)
    rng = np.random.default_rng(seed)
    for step in range(1, steps + 1):
        action = choose_action(belief, config, strategy='maxce-plan', rng=rng)
        for joint in action.moved:
            if world.is_locked(joint, config):
                belief.add(failed_motion_observation(step, joint, config))
            else:
                config = {**config, joint: action.target[joint]}
        belief.add(Observation(step, action.query_joint, world.is_locked(action.query_joint, config), config, 'bench'))
    return belief, config


def decision_ms(belief: Belief, config: dict[str, float], strategy: str, runs: int = 5) -> float:
    """Median wall time of one decision [ms]."""
    times = []
    for run in range(runs):
        started = time.perf_counter()
        choose_action(belief, config, strategy=strategy, rng=np.random.default_rng(run))
        times.append(1000.0 * (time.perf_counter() - started))
    return statistics.median(times)


def main() -> None:
    """One line per joint count and step: median decision time of each strategy, belief memory."""
    keep_freed_memory()
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    print(f'{"joints":>6} {"step":>4} | {"maxce-plan [ms]":>15} {"maxce [ms]":>10} | {"belief [MB]":>11}')
    for joints in (10, 12):
        for steps in STEPS:
            plan, one, memory = [], [], []
            for seed in range(seeds):
                tracemalloc.start()
                belief, config = explored(seed, joints, steps)
                memory.append(tracemalloc.get_traced_memory()[1] / 1e6)
                tracemalloc.stop()
                plan.append(decision_ms(belief, config, 'maxce-plan'))
                one.append(decision_ms(belief, config, 'maxce'))
            print(f'{joints:>6} {steps:>4} | {statistics.median(plan):>15.1f} {statistics.median(one):>10.1f} | '
                  f'{max(memory):>11.1f}')


if __name__ == '__main__':
    main()
