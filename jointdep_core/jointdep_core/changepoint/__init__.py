"""Change points in F/T profiles: virtual friction (eq. 10), Bayesian detection, joint-space borders (eq. 7)."""

from jointdep_core.changepoint.bayesian import BayesianDetector, NormalGammaPrior
from jointdep_core.changepoint.errors import ChangePointError, ProfileError
from jointdep_core.changepoint.friction import VirtualFriction, applied_force, virtual_friction
from jointdep_core.changepoint.joint_space import SegmentationBuilder
from jointdep_core.changepoint.learner import JointProfileLearner, default_bin_width
from jointdep_core.changepoint.motion import MotionChanges, detect_motion
from jointdep_core.changepoint.profile import MotionProfile, read_profile_csv, write_profile_csv
from jointdep_core.changepoint.synthetic import PiecewiseConstant, piecewise_constant

__all__ = [
    'BayesianDetector', 'ChangePointError', 'JointProfileLearner', 'MotionChanges', 'MotionProfile', 'NormalGammaPrior',
    'PiecewiseConstant', 'ProfileError', 'SegmentationBuilder', 'VirtualFriction', 'applied_force',
    'default_bin_width', 'detect_motion', 'piecewise_constant', 'read_profile_csv', 'virtual_friction',
    'write_profile_csv',
]
