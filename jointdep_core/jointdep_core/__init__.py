"""jointdep_core: the joint dependency model of Kulick, Otte and Toussaint (ICRA 2015), without ROS."""

from jointdep_core.errors import JointdepError

__all__ = ['JointdepError']
