"""Plain-loop evaluation of the dependency model (eq. 5, 6, 9) and small random cases, for the core tests."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from jointdep_core.belief import Belief
from jointdep_core.observations import Observation
from jointdep_core.segments import Segmentation
from jointdep_core.world import Joint

ALPHA = (0.1, 0.1)
WIDTH = 0.1


def small_joints() -> tuple[Joint, ...]:
    """Three joints of range [0, 1] with 10 bins of 0.1 each."""
    places = [(0.0, 0.0, 0.0), (0.3, 0.1, 0.0), (1.0, -0.5, 0.4)]
    return tuple(Joint(f'j{n}', 'revolute', 0.0, 1.0, places[n], (0.0, 0.0, 1.0), 'thing', None, 0.1)
                 for n in range(3))


def random_segmentations(rng: np.random.Generator) -> dict[str, Segmentation]:
    return {f'j{n}': Segmentation(f'j{n}', 0.0, 1.0, WIDTH, rng.uniform(0.0, 0.6, 10)) for n in range(3)}


@dataclass(frozen=True)
class RandomCase:
    """A small random problem: the belief under test and the plain data the brute force needs."""

    joints: tuple[Joint, ...]
    observations: list[Observation]
    borders: dict[str, list[float]]
    belief: Belief


def random_case(rng: np.random.Generator, count: int) -> RandomCase:
    """Three joints, random border probabilities and `count` random observations, already in a Belief."""
    joints = small_joints()
    segmentations = random_segmentations(rng)
    observations = random_observations(rng, count)
    belief = Belief(joints, segmentations=segmentations)
    belief.extend(observations)
    return RandomCase(joints, observations, {name: list(seg.border_probability)
                                             for name, seg in segmentations.items()}, belief)


def random_observations(rng: np.random.Generator, count: int) -> list[Observation]:
    return [Observation(step, f'j{rng.integers(3)}', bool(rng.integers(2)),
                        {f'j{n}': float(rng.uniform(0.0, 1.0)) for n in range(3)}, 'test')
            for step in range(count)]


def brute_prior(joints: tuple[Joint, ...]) -> list[list[float]]:
    rows = []
    for j, target in enumerate(joints):
        closeness = [0.0 if i == j else 1.0 / math.dist(target.position, other.position)
                     for i, other in enumerate(joints)]
        rows.append([0.3 * c / sum(closeness) for c in closeness] + [0.7])
    return rows


def brute_weight(border: list[float], x: float, y: float) -> float:
    bx = min(max(math.floor(x / WIDTH), 0), len(border) - 1)
    by = min(max(math.floor(y / WIDTH), 0), len(border) - 1)
    weight = 1.0
    for q in range(min(bx, by), max(bx, by)):
        weight *= 1.0 - border[q]
    return weight


def brute_likelihood(joint: str, hypothesis: int, observations: list[Observation],
                     borders: dict[str, list[float]]) -> float:
    names = sorted(borders)
    mine = [o for o in observations if o.joint == joint]
    likelihood = 1.0
    for m, now in enumerate(mine):
        same = ALPHA[int(now.locked)]
        total = sum(ALPHA)
        for before in mine[:m]:
            if hypothesis == len(names):
                weight = 1.0
            else:
                master = names[hypothesis]
                weight = brute_weight(borders[master], before.positions[master], now.positions[master])
            total += weight
            if before.locked == now.locked:
                same += weight
        likelihood *= same / total
    return likelihood


def brute_posterior(joints: tuple[Joint, ...], observations: list[Observation],
                    borders: dict[str, list[float]]) -> list[list[float]]:
    prior = brute_prior(joints)
    rows = []
    for j, joint in enumerate(joints):
        unnormalised = [prior[j][h] * brute_likelihood(joint.name, h, observations, borders)
                        for h in range(len(joints) + 1)]
        rows.append([u / sum(unnormalised) for u in unnormalised])
    return rows


def brute_scores(joints: tuple[Joint, ...], observations: list[Observation], borders: dict[str, list[float]],
                 config: dict[str, float], joint: int) -> dict[str, float]:
    """Expected KL, cross-entropy and posterior entropy of querying `joint` at `config`, by augmenting
    the observation list with each outcome and recomputing the posterior from scratch."""
    name = joints[joint].name
    prior = brute_prior(joints)[joint]
    hypotheses = range(len(joints) + 1)
    before = brute_posterior(joints, observations, borders)[joint]
    evidence = sum(prior[h] * brute_likelihood(name, h, observations, borders) for h in hypotheses)
    scores = {'kl': 0.0, 'cross_entropy': 0.0, 'expected_entropy': 0.0}
    for locked in (False, True):
        extended = [*observations, Observation(len(observations), name, locked, config, 'probe')]
        outcome = sum(prior[h] * brute_likelihood(name, h, extended, borders) for h in hypotheses) / evidence
        after = brute_posterior(joints, extended, borders)[joint]
        kl = sum(p * math.log(p / q) for p, q in zip(before, after) if p > 0.0)
        cross = -sum(p * math.log(q) for p, q in zip(before, after) if p > 0.0)
        entropy = -sum(q * math.log(q) for q in after if q > 0.0)
        scores['kl'] += outcome * kl
        scores['cross_entropy'] += outcome * cross
        scores['expected_entropy'] += outcome * entropy
    return scores
