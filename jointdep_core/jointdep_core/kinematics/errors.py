"""The error the kinematics raise: a bad robot description, frame, joint or unreachable pose, named in the message."""

from jointdep_core.errors import JointdepError

__all__ = ['KinematicsError']


class KinematicsError(JointdepError):
    """The robot model or the grasp cannot do what was asked; the message names the frame, joint or value."""
