"""Errors of change-point detection and of the motion profiles it reads, under JointdepError."""

from jointdep_core.errors import JointdepError


class ChangePointError(JointdepError):
    """A change-point setting or signal is unusable (non-finite, too short, detector not fitted)."""


class ProfileError(ChangePointError):
    """A motion profile (CSV file or arrays of t, position, velocity, force) is malformed."""
