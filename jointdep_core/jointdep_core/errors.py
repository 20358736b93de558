"""The root of every error jointdep raises, so callers can catch all of them at once."""


class JointdepError(Exception):
    """Base class of all jointdep errors; the message names what was wrong."""
