"""Plain-loop evaluation of the dependency model (eq. 5, 6, 9, master pairs, unreliable answers) and random cases."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from jointdep_core.belief import Belief
from jointdep_core.observations import Observation
from jointdep_core.segments import Segmentation
from jointdep_core.world import Joint

ALPHA = (0.003, 0.003)              # a master set's segment cells (unlocked, locked)
INDEPENDENT_ALPHA = (1.0, 0.001)    # the single cell of independence
WIDTH = 0.1
PENALTY = 0.25
NAMES = ('j0', 'j1', 'j2', 'j3')


def small_joints(count: int = 3) -> tuple[Joint, ...]:
    """Three (or four) joints of range [0, 1] with 10 bins of 0.1 each."""
    places = [(0.0, 0.0, 0.0), (0.3, 0.1, 0.0), (1.0, -0.5, 0.4), (-0.2, 0.6, 0.1)]
    return tuple(Joint(f'j{n}', 'revolute', 0.0, 1.0, places[n], (0.0, 0.0, 1.0), 'thing', None, 0.1)
                 for n in range(count))


def random_segmentations(rng: np.random.Generator, count: int = 3) -> dict[str, Segmentation]:
    return {f'j{n}': Segmentation(f'j{n}', 0.0, 1.0, WIDTH, rng.uniform(0.0, 0.6, 10)) for n in range(count)}


@dataclass(frozen=True)
class RandomCase:
    """A small random problem: the belief under test and the plain data the brute force needs."""

    joints: tuple[Joint, ...]
    observations: list[Observation]
    borders: dict[str, list[float]]
    belief: Belief


def random_case(rng: np.random.Generator, count: int, *, max_masters: int = 1, joints: int = 3,
                p_wrong: float = 0.0, **model: tuple[float, float]) -> RandomCase:
    """Random border probabilities and `count` random observations (each wrong with `p_wrong`), in a Belief
    (`model`: its alpha and independent_alpha, if not the defaults)."""
    members = small_joints(joints)
    segmentations = random_segmentations(rng, joints)
    observations = random_observations(rng, count, joints=joints, p_wrong=p_wrong)
    belief = Belief(members, segmentations=segmentations, max_masters=max_masters, **model)
    belief.extend(observations)
    return RandomCase(members, observations, {name: list(seg.border_probability)
                                              for name, seg in segmentations.items()}, belief)


def random_observations(rng: np.random.Generator, count: int, *, joints: int = 3,
                        p_wrong: float = 0.0) -> list[Observation]:
    return [Observation(step, f'j{rng.integers(joints)}', bool(rng.integers(2)),
                        {f'j{n}': float(rng.uniform(0.0, 1.0)) for n in range(joints)}, 'test', p_wrong=p_wrong)
            for step in range(count)]


def master_sets(count: int, max_masters: int) -> list[tuple[int, ...]]:
    """Hypothesis columns in the Belief's order: every single master, every pair (if allowed), then ()."""
    singles = [(i,) for i in range(count)]
    pairs = list(itertools.combinations(range(count), 2)) if max_masters > 1 else []
    return [*singles, *pairs, ()]


def brute_prior(joints: tuple[Joint, ...], max_masters: int = 1) -> list[list[float]]:
    """Independence 0.7; a master set S of j shares 0.3 in proportion to PENALTY^(|S|-1) prod q_j(i)."""
    rows = []
    for j, target in enumerate(joints):
        closeness = [0.0 if i == j else 1.0 / math.dist(target.position, other.position)
                     for i, other in enumerate(joints)]
        share = [c / sum(closeness) for c in closeness]
        weights = []
        for members in master_sets(len(joints), max_masters)[:-1]:
            weight = PENALTY ** (len(members) - 1)
            for member in members:
                weight *= share[member]
            weights.append(weight)
        rows.append([0.3 * w / sum(weights) for w in weights] + [0.7])
    return rows


def brute_weight(border: list[float], x: float, y: float) -> float:
    bx = min(max(math.floor(x / WIDTH), 0), len(border) - 1)
    by = min(max(math.floor(y / WIDTH), 0), len(border) - 1)
    weight = 1.0
    for q in range(min(bx, by), max(bx, by)):
        weight *= 1.0 - border[q]
    return weight


def pair_weight(masters: tuple[str, ...], borders: dict[str, list[float]], before: Observation,
                now: Observation) -> float:
    """Product of the same-segment weights of every master (1 for independence)."""
    weight = 1.0
    for master in masters:
        weight *= brute_weight(borders[master], before.positions[master], now.positions[master])
    return weight


def brute_likelihood(joint: str, masters: tuple[str, ...], observations: list[Observation],
                     borders: dict[str, list[float]]) -> float:
    """Sequential Dirichlet-multinomial; an answer wrong with p counts as soft observation (the Belief's rule)."""
    mine = [o for o in observations if o.joint == joint]
    alpha = ALPHA if masters else INDEPENDENT_ALPHA
    likelihood = 1.0
    locked_share: list[float] = []
    for m, now in enumerate(mine):
        locked = alpha[1]
        total = sum(alpha)
        for before, share in zip(mine[:m], locked_share):
            weight = pair_weight(masters, borders, before, now)
            total += weight
            locked += weight * share
        p_locked = locked / total
        answered = p_locked if now.locked else 1.0 - p_locked
        kept, flipped = (1.0 - now.p_wrong) * answered, now.p_wrong * (1.0 - answered)
        likelihood *= kept + flipped
        locked_share.append((kept if now.locked else flipped) / (kept + flipped))
    return likelihood


def brute_exact_likelihood(joint: str, masters: tuple[str, ...], observations: list[Observation],
                           borders: dict[str, list[float]]) -> float:
    """P(answers | D^j = masters) summed over all 2^M true locking states behind the answers."""
    mine = [o for o in observations if o.joint == joint]
    alpha = ALPHA if masters else INDEPENDENT_ALPHA
    likelihood = 0.0
    for states in itertools.product((False, True), repeat=len(mine)):
        term = 1.0
        for m, (now, state) in enumerate(zip(mine, states)):
            same = alpha[int(state)]
            total = sum(alpha)
            for before, earlier in zip(mine[:m], states[:m]):
                weight = pair_weight(masters, borders, before, now)
                total += weight
                same += weight * (earlier == state)
            term *= same / total * (1.0 - now.p_wrong if state == now.locked else now.p_wrong)
        likelihood += term
    return likelihood


def brute_posterior(joints: tuple[Joint, ...], observations: list[Observation], borders: dict[str, list[float]],
                    max_masters: int = 1, *, exact: bool = False) -> list[list[float]]:
    """Posterior rows laid out like Belief.posterior_matrix; `exact` sums over the latent true states."""
    prior = brute_prior(joints, max_masters)
    names = [joint.name for joint in joints]
    rule = brute_exact_likelihood if exact else brute_likelihood
    rows = []
    for j, joint in enumerate(joints):
        unnormalised = [prior[j][h] * rule(joint.name, tuple(names[i] for i in members), observations, borders)
                        for h, members in enumerate(master_sets(len(joints), max_masters))]
        rows.append([u / sum(unnormalised) for u in unnormalised])
    return rows


def brute_scores(joints: tuple[Joint, ...], observations: list[Observation], borders: dict[str, list[float]],
                 config: dict[str, float], joint: int, max_masters: int = 1) -> dict[str, float]:
    """Expected KL, cross-entropy and posterior entropy of querying `joint` at `config`, by augmenting
    the observation list with each outcome and recomputing the posterior from scratch."""
    name = joints[joint].name
    names = [member.name for member in joints]
    prior = brute_prior(joints, max_masters)[joint]
    hypotheses = [tuple(names[i] for i in members) for members in master_sets(len(joints), max_masters)]
    before = brute_posterior(joints, observations, borders, max_masters)[joint]
    evidence = sum(p * brute_likelihood(name, h, observations, borders) for p, h in zip(prior, hypotheses))
    scores = {'kl': 0.0, 'cross_entropy': 0.0, 'expected_entropy': 0.0}
    for locked in (False, True):
        extended = [*observations, Observation(len(observations), name, locked, config, 'probe')]
        outcome = sum(p * brute_likelihood(name, h, extended, borders) for p, h in zip(prior, hypotheses)) / evidence
        after = brute_posterior(joints, extended, borders, max_masters)[joint]
        kl = sum(p * math.log(p / q) for p, q in zip(before, after) if p > 0.0)
        cross = -sum(p * math.log(q) for p, q in zip(before, after) if p > 0.0)
        entropy = -sum(q * math.log(q) for q in after if q > 0.0)
        scores['kl'] += outcome * kl
        scores['cross_entropy'] += outcome * cross
        scores['expected_entropy'] += outcome * entropy
    return scores
