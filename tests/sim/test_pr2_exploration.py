"""The paper's real experiment with the whole PR2, in-process: MaxCE learns drawer <- key through proprioception.

The core Explorer (initial sweep, then MaxCE actions) runs on a Pr2World through Pr2Driver: motions
by the arm, borders learned from the felt furniture states (forward kinematics, projected wrist
wrench), queries answered by the simulator's locking truth at the felt configuration. The
furniture's true configuration is never read (Pr2Driver only sees Pr2Mover's proprioception).
"""

from __future__ import annotations

import pytest
from jointdep_core.belief import Belief
from jointdep_core.explorer import Explorer, ExplorerSettings, Record
from jointdep_core.world import load_world

from jointdep_sim.pr2_mover import Pr2Driver, Pr2Mover
from jointdep_sim.pr2_robot import Pr2World


@pytest.mark.parametrize('seed', [0, 1])
def test_eight_maxce_actions_of_the_whole_pr2_find_the_key_locks_the_drawer(seed: int) -> None:
    world = load_world('pr2_cabinet')
    belief = Belief(world)
    steps: list[int] = []

    def record(command: Record, current: Belief) -> None:
        if command.report is not None and command.report.action is not None:
            steps.append(command.report.step)

    with Pr2World(world, seed=seed) as sim:
        driver = Pr2Driver(world, Pr2Mover(sim), belief, on_record=record)
        truth_reads: list[str] = []
        oracle = [False]
        configuration, raw, locked = sim.configuration, sim.raw_configuration, sim.locked

        def watched(read):                              # a read of the furniture's true configuration
            def read_truth():
                if not oracle[0]:
                    truth_reads.append(read.__name__)
                return read()
            return read_truth

        def answer(joint: str) -> bool:                 # the sim oracle may look: that is its job
            oracle[0] = True
            try:
                return locked(joint)
            finally:
                oracle[0] = False

        sim.configuration, sim.raw_configuration = watched(configuration), watched(raw)   # type: ignore[method-assign]
        sim.locked = answer                                                                # type: ignore[method-assign]
        driver.run(Explorer(world, ExplorerSettings(actions=8, seed=(seed,))))
    assert steps == list(range(1, 9))
    assert not truth_reads                          # the loop never read the furniture's true configuration
    assert belief.posterior('drawer')['key'] >= 0.9
    assert belief.posterior('key')['independent'] > belief.posterior('key')['drawer']
