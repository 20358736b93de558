"""MaxCE on pr2_cabinet with the key's feedback borders known: the drawer's master is found in few actions."""

from __future__ import annotations

import numpy as np
import pytest

from jointdep_core.belief import Belief
from jointdep_core.explorer import Explorer, ExplorerSettings, Record
from jointdep_core.ideal import IdealDriver
from jointdep_core.segments import Segmentation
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
    """Run the core Explorer (MaxCE, no sweep) against the world's ground truth: one history line per step."""
    history = []

    def record(command: Record, current: Belief) -> None:
        report = command.report
        if report is None or report.action is None:
            return
        line = (f'action {report.step}: target drawer={report.action.target["drawer"]:.3f} m '
                f'key={report.action.target["key"]:.3f} rad'
                f'{" (motion failed: " + report.failed_motion + " locked)" if report.failed_motion else ""}, '
                f'query {report.query} -> {"locked" if report.locked else "free"}, score {report.action.score:.4f}; '
                f'P(drawer<-key)={current.posterior("drawer")["key"]:.3f} '
                f'P(key independent)={current.posterior("key")["independent"]:.3f}')
        print(line)
        history.append((line, current.posterior('drawer')['key'], current.posterior('key')))

    settings = ExplorerSettings(actions=actions, seed=(seed,), sweep=False, learn_borders=False)
    IdealDriver(world, belief, on_record=record).run(Explorer(world, settings))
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
