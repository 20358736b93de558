"""Every observation an exploration makes has an identity of its own: (exploration, step, index within the step)."""

from __future__ import annotations

from collections import Counter

from jointdep_core.belief import Belief
from jointdep_core.explorer import Explorer, ExplorerSettings, Record
from jointdep_core.ideal import IdealDriver
from jointdep_core.observations import FAILED_MOTION, SWEEP, observation_identity
from jointdep_core.world import load_world


def test_the_observations_of_a_step_are_numbered_and_no_two_share_an_identity() -> None:
    world = load_world('pr2_cabinet')
    records: list[Record] = []
    driver = IdealDriver(world, Belief(world), on_record=lambda record, _belief: records.append(record))
    driver.run(Explorer(world, ExplorerSettings(strategy='random', actions=25, candidates=50, seed=(3,),
                                                exploration='x1')))
    observations = [o for record in records for o in record.observations]
    assert all([o.index for o in record.observations] == list(range(len(record.observations))) for record in records)
    identities = [observation_identity(o) for o in observations]
    assert len(set(identities)) == len(identities) == len(driver.belief.observations)
    assert all(exploration == 'x1' for exploration, _, _ in identities)
    sources = {o.step: {p.source for p in observations if p.step == o.step} for o in observations}
    assert sources[0] == {SWEEP} and sum(1 for o in observations if o.step == 0) == len(world.joints)
    # steps with a failed motion and a query: two observations of one step, told apart by their index
    both = [step for step, found in sources.items() if FAILED_MOTION in found and len(found) > 1]
    assert both, Counter(o.source for o in observations)
