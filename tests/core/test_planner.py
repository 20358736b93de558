"""The planning explorer: it plans through a master it believes in, makes no motion it knows to be blocked,
and is reproducible from its generator."""

from __future__ import annotations

import numpy as np
import pytest
from jointdep_core.belief import Belief
from jointdep_core.changepoint.stream import BorderLearning
from jointdep_core.observations import Observation, sweep_observation
from jointdep_core.planner import plan_choice, representative_targets
from jointdep_core.segments import Segmentation
from jointdep_core.strategies import choose_action, motion_failure_probability
from jointdep_core.world import load_world

WINDOW = (2.7925, 3.1416)     # lockbox_chain: bolt i turns only while bolt i-1 stands in 160-180 degrees


def _known_borders_belief() -> Belief:
    """lockbox_chain with its window edges as certain borders, bolt1 <- bolt0 learned from twelve answers and
    every other bolt seen locked with bolt0 open and closed: only opening bolt1 can tell more."""
    world = load_world('lockbox_chain')
    segmentations = {}
    for joint in world.joints:
        constant = Belief(world).segmentation(joint.name)
        border = np.full(constant.bins, 1e-3)
        border[constant.bin_of(np.array(WINDOW))] = 1.0
        segmentations[joint.name] = Segmentation(joint.name, constant.lower, constant.upper, constant.bin_width,
                                                 border)
    belief = Belief(world, segmentations=segmentations)
    closed = {name: 0.0 for name in world.names}
    opened = {**closed, 'bolt0': 3.0}
    belief.extend(sweep_observation(name, not world.is_locked(name, closed), closed) for name in world.names)
    asked = [(opened, 'bolt1'), (closed, 'bolt1')] * 6 + [(config, joint) for config in (opened, closed) for joint in
                                                          ('bolt2', 'bolt3', 'bolt4', 'bolt0') for _ in range(3)]
    belief.extend(Observation(step, joint, world.is_locked(joint, config), config, 'test')
                  for step, (config, joint) in enumerate(asked, start=1))
    return belief


def test_the_planner_opens_the_known_master_first_to_move_the_joint_behind_it() -> None:
    belief = _known_borders_belief()
    current = np.zeros(len(belief.names))
    choice = plan_choice(belief, current, rng=np.random.default_rng(0), candidates=500, objective='kl')
    moved = np.flatnonzero(choice.target != current)
    assert [belief.names[int(j)] for j in moved] == ['bolt0']
    assert WINDOW[0] <= choice.target[0] <= WINDOW[1]
    assert [belief.names[joint] for joint, _ in choice.rest] == ['bolt1']
    one_step = choose_action(belief, dict.fromkeys(belief.names, 0.0), strategy='maxce', rng=np.random.default_rng(0),
                             candidates=500)
    assert choice.score > 10 * one_step.score       # information per motion of the plan against one step's


@pytest.mark.parametrize('seed', range(4))
def test_a_plans_first_motion_is_one_the_planner_believes_runs(seed: int) -> None:
    belief = _known_borders_belief()
    current = np.zeros(len(belief.names))
    action = choose_action(belief, dict.fromkeys(belief.names, 0.0), strategy='maxce-plan',
                           rng=np.random.default_rng(seed), candidates=500)
    target = belief.config_vector(action.target)
    assert motion_failure_probability(belief, np.stack([current, target]))[1] < 0.5
    assert action.plan and action.plan[0][0] == 'bolt1'


def test_the_same_generator_gives_the_same_plan() -> None:
    belief = _known_borders_belief()
    actions = [choose_action(belief, dict.fromkeys(belief.names, 0.0), strategy='maxce-plan',
                             rng=np.random.default_rng(7), candidates=300) for _ in range(2)]
    assert actions[0] == actions[1]


def test_representative_targets_are_the_limits_and_the_centres_of_the_believed_segments() -> None:
    belief = _known_borders_belief()
    targets = representative_targets(belief, 0, 0.0)
    assert targets[-1] == pytest.approx(3.1416)
    assert any(WINDOW[0] < t < WINDOW[1] for t in targets) and any(0.2 < t < WINDOW[0] for t in targets)
    assert all(t > 0.05 for t in targets)            # the start's own bin is no target


def test_a_joint_found_locked_counts_as_locked_again_with_every_joint_in_the_same_segments_only() -> None:
    from jointdep_core.planner import _Blocked
    belief = _known_borders_belief()
    blocked = _Blocked(belief)
    names = list(belief.names)
    same = np.array([1.0, 0.5, 2.0, 0.0, 1.5])          # every bolt below its window, as at the start
    assert blocked.here(same).tolist() == [False, True, True, True, True]     # the sweep found bolt1-4 locked
    opened = same.copy()
    opened[names.index('bolt0')] = 3.0                   # bolt0 in its window: another segment
    assert blocked.here(opened).tolist() == [False, False, True, True, True]  # bolt1 answered free there


def test_a_profile_never_learned_from_plans_as_the_baseline() -> None:
    """cpd_node publishes every joint's profile before its first motion, and maxce_node rebuilds its belief with
    them: the planner must choose as the batch runner's belief, which never got them."""
    world = load_world('lockbox_chain')
    learning = BorderLearning(world.joints)
    closed = dict.fromkeys(world.names, 0.0)
    sweep = [sweep_observation(name, not world.is_locked(name, closed), closed) for name in world.names]
    plain = Belief(world)
    given = Belief(world, segmentations={name: learning.segmentation(name) for name in world.names[:2]})
    for name in world.names[2:]:
        given.set_segmentation(learning.segmentation(name))
    for belief in (plain, given):
        belief.extend(sweep)
    assert not any(given.learned(name) for name in world.names)
    current = np.zeros(len(world.names))
    choices = [plan_choice(belief, current, rng=np.random.default_rng(3), candidates=300, objective='kl')
               for belief in (plain, given)]
    assert choices[1].target.tolist() == choices[0].target.tolist()
    assert (choices[1].query, choices[1].score) == (choices[0].query, choices[0].score)
    learned = Segmentation(**{**vars(learning.segmentation('bolt0')), 'samples': 1})
    given.set_segmentation(learned)          # borders of the baseline, but learned from a motion
    assert given.learned('bolt0')


def test_a_query_of_a_joint_never_seen_free_is_credited_its_chance_to_open() -> None:
    from jointdep_core.planner import OPENING, _never_free, _with_opening
    from jointdep_core.strategies import scores_and_predictive
    belief = _known_borders_belief()
    names = list(belief.names)
    configs = np.zeros((2, len(names)))
    configs[1, [names.index('bolt0'), names.index('bolt1')]] = 3.0     # bolt0 and bolt1 in their windows
    locked = scores_and_predictive(belief, configs, objective='cross_entropy')[1]
    credited = _with_opening(np.zeros_like(locked), locked, _never_free(belief))
    seen_free = [names.index('bolt0'), names.index('bolt1')]           # free in the sweep, answered free
    assert credited[:, seen_free].tolist() == [[0.0, 0.0], [0.0, 0.0]]
    never = [names.index(name) for name in ('bolt2', 'bolt3', 'bolt4')]
    assert credited[:, never] == pytest.approx(OPENING * (1.0 - locked[:, never]))
    bolt2 = names.index('bolt2')
    assert credited[1, bolt2] > 0.1 > credited[0, bolt2]                # bolt1 open: bolt2 may be free
