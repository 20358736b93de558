"""Planning MaxCE: short sequences of motions that make a query informative, not only one-joint moves.

One-step MaxCE scores moving one joint from where the furniture stands, then querying. Two things
keep it from lockboxes: a joint behind a closed master cannot be moved, so the query that would tell
its master needs two or three motions first; and a joint whose borders were never learned (it was
locked through the sweep) looks like one segment, so moving it promises nothing. The planner adds:

- **Border learning foreseen.** Moving a joint whose borders are still the constant baseline
  teaches them (the border learning runs after the motion, before the query). With probability
  1 - w (w the baseline's same-segment weight between start and target) the target lies in a new
  segment, where every hypothesis containing the joint has no data; with probability w it lies in
  the same one. The move is scored as that mixture instead of at the averaged weight w.
- **What a motion tells.** A one-joint motion is an observation of its joint (it ran or was stopped,
  see jointdep_core.explorer), counted with the query of another joint.
- **Opening.** A joint never seen free (no free answer, no motion of it that ran) hides its borders
  and every lock it holds, which no hypothesis of the current belief can price: only once it moves
  can its slaves be found. Querying such a joint is credited OPENING nats times the belief's
  P(free) there, in single steps and in every motion of a plan, so that the explorer opens the
  structure instead of re-asking what it has opened.
- **No motion known to be blocked.** A joint found locked before with every joint in the same
  believed segments is not moved (the furniture is deterministic), nor one believed locked with 0.99.
  Trying a joint believed locked but never tried where the furniture stands is a second test in the
  same action, beside the query.
- **Plans.** From the current configuration, every joint believed free is moved to each of a few
  representative targets (its limits and the centres of its believed segments); a joint that such a
  motion is believed to free (believed locked before, free after) is then moved in turn, up to
  `horizon` motions. A plan's value is the sum over its motions of the probability that every motion
  so far runs times the best query's expected information there, per motion; motions believed
  blocked are never planned. The best plan is compared with the best single step by that rate, and
  only its first motion is carried out: the next step plans again on the new belief.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from jointdep_core.belief import Belief
from jointdep_core.candidates import candidate_configurations
from jointdep_core.segments import AMBIGUOUS_BORDER
from jointdep_core.strategies import (answered, expect_motion_failures, motion_failure_probability,
                                      objective_from_locked, scores_and_predictive, truly_locked)

__all__ = ['DEFAULT_HORIZON', 'PlannedChoice', 'plan_choice', 'representative_targets']

DEFAULT_HORIZON = 3
LOCKED = 0.5            # a joint believed locked with at least this probability is not moved by a plan
BLOCKED = 0.99          # ... nor tried at all from this probability on
MAX_TARGETS = 5         # representative targets per joint
MAX_NODES = 256         # plan nodes scored per motion of the horizon
MIN_SEGMENT_BINS = 3    # narrower believed segments are no targets (a border bin's neighbours)
OPENING = 2.0           # nats credited per unit P(free) to a query of a joint never seen free
_TIE = 1e-9             # relative score difference below which two choices count as equal


@dataclass(frozen=True)
class PlannedChoice:
    """The configuration to move to now, the joint to query there, the score, and the rest of the plan."""

    target: NDArray[np.float64]
    query: int
    score: float
    rest: tuple[tuple[int, float], ...]


@dataclass
class _Node:
    """A plan so far: where it leads, its motions, the chance they all run and the information gathered."""

    config: NDArray[np.float64]
    moves: tuple[tuple[int, float], ...]
    probability: float
    value: float
    before: NDArray[np.float64]           # P(joint locked) before the node's last motion, every joint
    locked: NDArray[np.float64]           # ... and after it
    scores: NDArray[np.float64]           # the expected information of querying each joint here


class _Blocked:
    """Where joints were found locked, two configurations being the same when every joint lies in the same
    believed segment: the furniture is deterministic, so a motion stopped there before would be stopped again."""

    def __init__(self, belief: Belief) -> None:
        self._belief = belief
        self._segment = []
        for name in belief.names:
            border = belief.segmentation(name).border_probability > AMBIGUOUS_BORDER
            self._segment.append(np.concatenate([[0], np.cumsum(border[:-1])]))
        self._locked: list[set[tuple[int, ...]]] = [set() for _ in belief.names]
        for observation in belief.observations:
            if observation.locked:
                config = belief.config_vector(observation.positions)
                self._locked[belief.index(observation.joint)].add(self._segments(config))

    def _segments(self, config: NDArray[np.float64]) -> tuple[int, ...]:
        """The believed segment of every joint at `config`."""
        return tuple(int(self._segment[column][self._belief.segmentation(name).bin_of(config[column])])
                     for column, name in enumerate(self._belief.names))

    def here(self, config: NDArray[np.float64]) -> NDArray[np.bool_]:
        """(N,): whether each joint was found locked already at (the segments of) `config`."""
        segments = self._segments(config)
        return np.array([segments in locked for locked in self._locked])


def plan_choice(belief: Belief, current: NDArray[np.float64], *, rng: np.random.Generator, candidates: int,
                objective: str, horizon: int = DEFAULT_HORIZON, p_wrong: float = 0.0) -> PlannedChoice:
    """The planner's next motion and query from `current` (see the module docstring); ties broken with `rng`."""
    configs = candidate_configurations(belief, current, count=candidates, rng=rng)
    representatives = [(joint, target) for joint in range(len(belief.names))
                        for target in representative_targets(belief, joint, float(current[joint]))]
    extra = np.tile(current, (len(representatives), 1))
    for row, (joint, target) in enumerate(representatives):
        extra[row, joint] = target
    configs = np.concatenate([configs, extra])
    raw, predicted = scores_and_predictive(belief, configs, objective=objective, p_wrong=p_wrong)
    never_free = _never_free(belief)
    scores = _with_opening(_foreseen(belief, configs, raw, objective=objective, p_wrong=p_wrong), predicted, never_free)
    single = expect_motion_failures(belief, configs, scores) + _motion_information(configs, scores)
    # a motion the belief predicts blocked, or that was blocked here before, is not made: it would tell nothing new
    moved = configs != current[None, :]
    blocked_before = np.where(moved.any(axis=1), _Blocked(belief).here(current)[moved.argmax(axis=1)], False)
    single[(motion_failure_probability(belief, configs) >= BLOCKED) | blocked_before] = -np.inf
    best = float(single.max())
    ties = np.flatnonzero(single.ravel() >= best - _tolerance(best))
    flat_row, flat_column = np.unravel_index(int(rng.choice(ties)), single.shape)
    choice = PlannedChoice(configs[int(flat_row)], int(flat_column), best, ())
    if horizon < 2:
        return choice
    plan = _best_plan(belief, configs, scores, truly_locked(predicted, p_wrong), never_free,
                      len(configs) - len(representatives), representatives,
                      objective=objective, horizon=horizon, p_wrong=p_wrong)
    if plan is None or plan[0] <= best + _tolerance(best):
        return choice
    rate, node = plan
    first_row = len(configs) - len(representatives) + representatives.index(node.moves[0])
    query = int(np.argmax(single[first_row]))
    return PlannedChoice(configs[first_row], query, rate, node.moves[1:])


def _tolerance(value: float) -> float:
    """Scores closer than this are equal: a belief rebuilt from its log (maxce_node) and one updated observation by
    observation (the batch runner) differ in the last bits, which must not change a choice."""
    return _TIE * max(1.0, abs(value))


def representative_targets(belief: Belief, joint: int, position: float) -> list[float]:
    """A few targets of `joint` that reach its other believed segments: its limits and the centres of the
    widest believed segments (bins whose border probability exceeds AMBIGUOUS_BORDER split them)."""
    spec = belief.joints[joint]
    segmentation = belief.segmentation(spec.name)
    width = segmentation.bin_width
    targets = [spec.lower, spec.upper]
    if belief.learned(spec.name):
        spans = sorted((span for span in segmentation.spans() if span[1] - span[0] + 1 >= MIN_SEGMENT_BINS),
                       key=lambda span: span[0] - span[1])
        targets += [segmentation.lower + 0.5 * (first + last + 1) * width for first, last in spans[:MAX_TARGETS - 2]]
    else:
        targets.append(0.5 * (spec.lower + spec.upper))
    here = int(segmentation.bin_of(position))
    chosen = sorted({round(float(np.clip(t, spec.lower, spec.upper)), 6) for t in targets})
    return [t for t in chosen if abs(int(segmentation.bin_of(t)) - here) > 1]


def _motion_information(configs: NDArray[np.float64], scores: NDArray[np.float64]) -> NDArray[np.float64]:
    """What each row's one-joint motion tells by running or being stopped (its joint's state where it
    starts, row 0: that joint's score there), for every query of another joint, as a (K, N) array."""
    moved = configs != configs[0][None, :]
    one = moved.sum(axis=1) == 1
    joint = moved.argmax(axis=1)
    information = np.where(one, scores[0][joint], 0.0)[:, None] * np.ones(scores.shape[1])[None, :]
    information[np.flatnonzero(one), joint[one]] = 0.0     # the query of the moved joint tells the same again
    return information


def _foreseen(belief: Belief, configs: NDArray[np.float64], scores: NDArray[np.float64], *, objective: str,
              p_wrong: float, base: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Scores with border learning foreseen for rows whose one moved joint (against `base`, default row 0)
    still has baseline borders (see the module docstring); other rows unchanged."""
    if not belief.use_changepoints:
        return scores
    origin = configs[0] if base is None else base
    moved = configs != origin[None, :]
    single = moved.sum(axis=1) == 1
    joint_moved = np.where(single, moved.argmax(axis=1), -1)
    unlearned = [j for j in np.unique(joint_moved[joint_moved >= 0]) if not belief.learned(belief.names[int(j)])]
    if not unlearned:
        return scores
    posterior = belief.posterior_matrix()
    here = answered(belief.hypothesis_locked(origin[None, :]), p_wrong)          # (1, N, H)
    stay = objective_from_locked(here, posterior, objective)[0]                   # (N,)
    fresh_locked = np.repeat(here, len(unlearned), axis=0)
    prior_locked = answered(np.array(belief.alpha[1] / sum(belief.alpha)), p_wrong)
    for row, joint in enumerate(unlearned):
        fresh_locked[row][:, belief.hypotheses.containing(int(joint))] = prior_locked
    fresh = objective_from_locked(fresh_locked, posterior, objective)              # (U, N)
    result = scores.copy()
    for row, joint in enumerate(unlearned):
        rows = np.flatnonzero(joint_moved == joint)
        weight = _same_segment(belief, int(joint), float(origin[joint]), configs[rows, joint])
        result[rows] = weight[:, None] * stay[None, :] + (1.0 - weight[:, None]) * fresh[row][None, :]
    return result


def _same_segment(belief: Belief, joint: int, start: float, targets: NDArray[np.float64]) -> NDArray[np.float64]:
    """The same-segment weight w(start, target) of eq. 6 for every target of `joint`."""
    segmentation = belief.segmentation(belief.names[joint])
    cost = np.concatenate([[0.0], np.cumsum(-np.log1p(-np.minimum(segmentation.border_probability, 1.0 - 1e-12)))])
    return np.exp(-np.abs(cost[segmentation.bin_of(targets)] - cost[segmentation.bin_of(start)]))


def _never_free(belief: Belief) -> NDArray[np.bool_]:
    """(N,): whether each joint has no "free" observation yet."""
    never = np.ones(len(belief.names), dtype=bool)
    for observation in belief.observations:
        if not observation.locked:
            never[belief.index(observation.joint)] = False
    return never


def _with_opening(scores: NDArray[np.float64], predicted: NDArray[np.float64],
                  never_free: NDArray[np.bool_]) -> NDArray[np.float64]:
    """`scores` (K, N) plus the opening value of every joint never seen free: OPENING times the chance its
    answer is "free", `predicted` being P(answer locked) at the same configurations (see the module docstring)."""
    return scores + OPENING * (1.0 - predicted) * never_free[None, :]


def _best_plan(belief: Belief, configs: NDArray[np.float64], scores: NDArray[np.float64],
               locked: NDArray[np.float64], never_free: NDArray[np.bool_], offset: int,
               representatives: list[tuple[int, float]], *,
               objective: str, horizon: int, p_wrong: float) -> tuple[float, _Node] | None:
    """The plan of two or more motions with the highest information per motion, and that rate.

    `configs` are plan_choice's, row 0 the current one, with their `scores` and P(truly locked) `locked`.
    """
    locked_now = locked[0]
    first = [row for row, (joint, _) in enumerate(representatives) if locked_now[joint] < LOCKED]
    if not first:
        return None
    first_configs = configs[offset + np.array(first)]
    first_locked = locked[offset + np.array(first)]
    frontier = []
    for index, row in enumerate(first):
        joint, target = representatives[row]
        probability = 1.0 - float(locked_now[joint])
        value = float(scores[0, joint]) + probability * float(np.delete(scores[offset + row], joint).max())
        frontier.append(_Node(first_configs[index], ((joint, target),), probability, value, locked_now,
                              first_locked[index], scores[offset + row]))
    best: tuple[float, _Node] | None = None
    for depth in range(2, horizon + 1):
        children: list[_Node] = []
        parents: list[_Node] = []          # parent of each child (a parent's children are consecutive)
        for node in sorted(frontier, key=lambda n: -n.probability):
            enabled = np.flatnonzero((node.locked < LOCKED) & (node.before >= LOCKED))
            for joint in enabled.tolist():
                for target in representative_targets(belief, int(joint), float(node.config[joint])):
                    config = node.config.copy()
                    config[joint] = target
                    probability = node.probability * (1.0 - float(node.locked[joint]))
                    value = node.value + node.probability * float(node.scores[joint])
                    children.append(_Node(config, (*node.moves, (int(joint), target)), probability, value,
                                          node.locked, node.locked, node.scores))
                    parents.append(node)
            if len(children) >= MAX_NODES:
                break
        if not children:
            break
        children, parents = children[:MAX_NODES], parents[:MAX_NODES]
        stacked = np.array([child.config for child in children])
        raw, predicted = scores_and_predictive(belief, stacked, objective=objective, p_wrong=p_wrong)
        foreseen = np.empty_like(raw)
        starts = [index for index in range(len(children)) if index == 0 or parents[index] is not parents[index - 1]]
        for start, stop in zip(starts, [*starts[1:], len(children)]):   # once per parent: its children share a base
            foreseen[start:stop] = _foreseen(belief, stacked[start:stop], raw[start:stop], objective=objective,
                                             p_wrong=p_wrong, base=parents[start].config)
        foreseen = _with_opening(foreseen, predicted, never_free)
        children_locked = truly_locked(predicted, p_wrong)
        for index, child in enumerate(children):
            child_scores = foreseen[index]
            last = child.moves[-1][0]
            child.value += child.probability * float(np.delete(child_scores, last).max())
            child.locked = children_locked[index]
            child.scores = child_scores
            rate = child.value / depth
            if best is None or rate > best[0] + _tolerance(best[0]):
                best = (rate, child)
        frontier = children
    return best
