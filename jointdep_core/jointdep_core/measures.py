"""The lockbox literature's measures of an exploration beside "correct": KL from the truth, joints opened, solved at.

All are computed from what both runners record (a posterior per joint, the positions after each step),
so the batch runner and the node graph report them alike.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence

from jointdep_core.world_types import World

__all__ = ['KL_FLOOR', 'opened_joints', 'solved_at', 'truth_kl']

# A true master set with a posterior below this counts as -log(KL_FLOOR) = 27.6 nat: sets the model
# cannot represent (three masters, or two with max_masters 1) stay finite in means.
KL_FLOOR = 1e-12


def truth_kl(posteriors: Mapping[str, Mapping[str, float]], truth: Mapping[str, str]) -> float:
    """KL(truth || posterior) summed over joints [nat]: sum of -log P(true master set), the truth a point mass.

    `posteriors` maps each joint to its candidates' probabilities (Belief.posteriors, the belief
    message), `truth` each joint to its true candidate name (World.truth_labels).
    """
    return float(sum(-math.log(max(float(posteriors[joint].get(label, 0.0)), KL_FLOOR))
                     for joint, label in truth.items()))


def opened_joints(world: World, swept: Iterable[str], configurations: Sequence[Mapping[str, float]]) -> list[int]:
    """How many joints have moved at least once after each configuration of `configurations`.

    `swept` are the joints the sweep moved; `configurations` start with the configuration before the
    first step, then the one after every step. A joint has moved when its position changed by more
    than a tenth of a degree or a tenth of a millimetre between two of them.
    """
    moved = set(swept)
    counts = [len(moved)]
    for before, after in zip(configurations, configurations[1:]):
        for joint in world.joints:
            tolerance = math.radians(0.1) if joint.type == 'revolute' else 1e-4
            if abs(float(after[joint.name]) - float(before[joint.name])) > tolerance:
                moved.add(joint.name)
        counts.append(len(moved))
    return counts


def solved_at(correct: Sequence[int], joints: int) -> int | None:
    """The first step (index of `correct`) at which every one of `joints` joints is correct, None if never."""
    return next((step for step, count in enumerate(correct) if count >= joints), None)
