"""The error of the bag tools: a bag that cannot be opened, read, written or played."""

from __future__ import annotations

from jointdep_core.errors import JointdepError


class BagError(JointdepError):
    """A bag problem; the message names the file (or topic) and what is wrong with it."""
