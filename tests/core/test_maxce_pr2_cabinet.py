"""MaxCE on pr2_cabinet with the key's feedback borders known: the drawer's master is found in few actions."""

from __future__ import annotations

import numpy as np
import pytest

from jointdep_core.belief import Belief
from jointdep_core.observations import Observation, failed_motion_observation
from jointdep_core.segments import Segmentation
from jointdep_core.strategies import choose_action
from jointdep_core.world import World, load_world


def cabinet_belief(world: World) -> Belief:
    """Border probability 0.9 in the bins of the key's feedback range ends, 1e-3 in every other bin."""
    segmentations = {}
    for name in world.names:
        constant = Belief(world).segmentation(name)
        border = np.full(constant.bins, 1e-3)
        for band in world.joint(name).feedback:
            border[constant.bin_of(np.array([band.lower, band.upper]))] = 0.9
        segmentations[name] = Segmentation(name, constant.lower, constant.upper, constant.bin_width, border)
    return Belief(world, segmentations=segmentations)


def explore(world: World, belief: Belief, seed: int, actions: int) -> list[tuple[str, float, dict[str, float]]]:
    """Run MaxCE against the world's ground truth; a motion of a locked joint fails and is evidence too."""
    rng = np.random.default_rng(seed)
    config = {'drawer': 0.0, 'key': 0.0}
    history = []
    for number in range(1, actions + 1):
        action = choose_action(belief, config, strategy='maxce', rng=rng)
        blocked = [joint for joint in action.moved if world.is_locked(joint, config)]
        if blocked:
            belief.add(failed_motion_observation(len(belief.observations), blocked[0], config))
        else:
            config = action.target
        locked = world.is_locked(action.query_joint, config)
        belief.add(Observation(len(belief.observations), action.query_joint, locked, config, 'sim'))
        line = (f'action {number}: target drawer={action.target["drawer"]:.3f} m key={action.target["key"]:.3f} rad'
                f'{" (motion failed: " + blocked[0] + " locked)" if blocked else ""}, query {action.query_joint} '
                f'-> {"locked" if locked else "free"}, score {action.score:.4f}; '
                f'P(drawer<-key)={belief.posterior("drawer")["key"]:.3f} '
                f'P(key independent)={belief.posterior("key")["independent"]:.3f}')
        print(line)
        history.append((line, belief.posterior('drawer')['key'], belief.posterior('key')))
    return history


@pytest.mark.parametrize('seed', range(5))
def test_maxce_finds_the_key_as_master_of_the_drawer(seed: int) -> None:
    world = load_world('pr2_cabinet')
    history = explore(world, cabinet_belief(world), seed, actions=8)
    drawer_key = [p for _, p, _ in history]
    assert max(drawer_key[:4]) > 0.5
    assert max(drawer_key) > 0.9
    for _, _, key in history:
        assert key['independent'] > key['drawer']
