"""The error the simulation raises: a bad move target, joint or setting, named in the message."""

from jointdep_core.errors import JointdepError

__all__ = ['SimulationError']


class SimulationError(JointdepError):
    """A request the simulation cannot carry out; the message names the joint or setting at fault."""
