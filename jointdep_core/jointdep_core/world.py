"""The world API in one import: world types, loading and validation, built-ins, random environments."""

from jointdep_core.random_env import random_environment
from jointdep_core.world_io import builtin_names, load_world, parse_world
from jointdep_core.world_types import JOINT_TYPES, FeedbackRange, Joint, Lock, World, WorldError

__all__ = [
    'JOINT_TYPES', 'FeedbackRange', 'Joint', 'Lock', 'World', 'WorldError',
    'builtin_names', 'load_world', 'parse_world', 'random_environment',
]
