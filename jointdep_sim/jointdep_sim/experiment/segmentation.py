"""Border probabilities of one joint from its sweep, with the same learner cpd_node runs."""

from __future__ import annotations

from jointdep_core.changepoint import JointProfileLearner
from jointdep_core.segments import Segmentation
from jointdep_core.world import Joint

from jointdep_sim.profile import Profile

__all__ = ['segment_profile']


def segment_profile(joint: Joint, profile: Profile) -> Segmentation:
    """Eq. 10 and Bayesian detection per bin traversal of the sweep, mapped to the belief's bins (eq. 7).

    Bins the sweep did not cross keep the baseline's constant border probability.
    """
    learner = JointProfileLearner(joint)
    learner.add_motion(profile.t, profile.position, profile.velocity, profile.force)
    return learner.segmentation()
