"""Errors of the node graph under jointdep's root error: bad messages, failed explorations."""

from jointdep_core.errors import JointdepError

__all__ = ['ConversionError', 'ExploreError']


class ConversionError(JointdepError):
    """A message cannot become a core value (mismatched names and positions, unknown joint, NaN)."""


class ExploreError(JointdepError):
    """An exploration run could not start or finish (world, processes, timeouts)."""
