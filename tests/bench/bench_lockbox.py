"""Benchmark: MaxCE in the core loop (world ground truth, no simulator) on the several-master worlds and Fig. 5 ones.

Borders are known: a certain border at both ends of every feedback range, as the change-point
detector reports a detent (border probability 1 in its bin), 1e-3 in every other bin. Every
episode starts at the lower limits with one sweep observation per joint; an action moves one
joint (a locked one does not move, which is an observation too) and queries one joint.
Usage: python tests/bench/bench_lockbox.py [SEEDS] [ACTIONS]
"""

from __future__ import annotations

import sys
import time

import numpy as np

from jointdep_core.belief import Belief, classification_correct
from jointdep_core.observations import Observation, failed_motion_observation, sweep_observation
from jointdep_core.segments import Segmentation
from jointdep_core.strategies import choose_action
from jointdep_core.world import World, load_world, random_environment

CHECKPOINTS = (10, 20, 30, 40)


def known_borders(world: World) -> dict[str, Segmentation]:
    """Border probability 1 in the bins of every feedback range end, 1e-3 elsewhere."""
    segmentations = {}
    for joint in world.joints:
        constant = Belief(world).segmentation(joint.name)
        border = np.full(constant.bins, 1e-3)
        for band in joint.feedback:
            border[constant.bin_of(np.array([band.lower, band.upper]))] = 1.0
        segmentations[joint.name] = Segmentation(joint.name, constant.lower, constant.upper, constant.bin_width,
                                                 border)
    return segmentations


def explore(world: World, seed: int, actions: int, max_masters: int) -> tuple[list[int], int]:
    """Correctly classified joints after every action, and how many motions failed."""
    belief = Belief(world, segmentations=known_borders(world), max_masters=max_masters)
    rng = np.random.default_rng(seed)
    config = {joint.name: joint.lower for joint in world.joints}
    belief.extend(sweep_observation(name, not world.is_locked(name, config), config) for name in world.names)
    truth = world.truth()
    correct, failures = [], 0
    for step in range(1, actions + 1):
        action = choose_action(belief, config, strategy='maxce', rng=rng)
        for joint in action.moved:
            if world.is_locked(joint, config):
                belief.add(failed_motion_observation(step, joint, config))
                failures += 1
            else:
                config = {**config, joint: action.target[joint]}
        belief.add(Observation(step, action.query_joint, world.is_locked(action.query_joint, config), config, 'bench'))
        correct.append(classification_correct(belief, truth))
    return correct, failures


def report(label: str, worlds: list[World], seeds: int, actions: int, max_masters: int) -> None:
    """One line: mean correct at the checkpoints over seeds (and worlds), failed motions, time."""
    start = time.perf_counter()
    runs = [explore(world, seed, actions, max_masters) for world in worlds for seed in range(seeds)]
    correct = np.array([run[0] for run in runs])
    means = ' '.join(f'{correct[:, k - 1].mean():5.2f}' for k in CHECKPOINTS if k <= actions)
    print(f'{label:<22} {max_masters:>7} | {means} | {np.mean([run[1] for run in runs]):5.1f} '
          f'| {time.perf_counter() - start:6.1f}')


def main() -> None:
    """Print mean correct classifications at 10/20/30/40 actions."""
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    actions = int(sys.argv[2]) if len(sys.argv) > 2 else 40
    print(f'{"world":<22} masters | ' + ' '.join(f'{k:>5}' for k in CHECKPOINTS if k <= actions)
          + ' | fails |   time [s]')
    for name in ('lockbox_chain', 'lockbox_two_masters', 'safe'):
        for max_masters in (1, 2):
            report(name, [load_world(name)], seeds, actions, max_masters)
    environments = [random_environment(env) for env in range(5)]
    for max_masters in (1, 2):
        report('random_0..4 (Fig. 5)', environments, max(1, seeds // 5), actions, max_masters)


if __name__ == '__main__':
    main()
