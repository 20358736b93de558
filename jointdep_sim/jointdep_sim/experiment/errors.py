"""The error of the batch experiment: bad settings, an output directory of another run, missing episodes."""

from jointdep_core.errors import JointdepError

__all__ = ['ExperimentError']


class ExperimentError(JointdepError):
    """The experiment cannot run or summarise as asked; the message names the bad value."""
