"""Robot and furniture kinematics (Pinocchio, imported lazily): proprioception of held furniture, arm motions."""

from jointdep_core.kinematics.arm import PR2_RIGHT_ARM, ArmPlanner, ArmStatus, ArmTrajectory, MotionWatch
from jointdep_core.kinematics.errors import KinematicsError
from jointdep_core.kinematics.furniture import FurnitureChain, grasp_rotation
from jointdep_core.kinematics.proprioception import (LIMIT_TOLERANCE, PR2_RIGHT_HAND, HandFrames, Proprioception,
                                                      WrenchProjector)
from jointdep_core.kinematics.robot import Pose, RobotModel

__all__ = [
    'LIMIT_TOLERANCE', 'PR2_RIGHT_ARM', 'PR2_RIGHT_HAND', 'ArmPlanner', 'ArmStatus', 'ArmTrajectory', 'FurnitureChain',
    'HandFrames', 'KinematicsError', 'MotionWatch', 'Pose', 'Proprioception', 'RobotModel', 'WrenchProjector',
    'grasp_rotation',
]
