"""The world API in one import: world types, loading and validation, built-ins, random environments."""

import re
from pathlib import Path

from jointdep_core.random_env import random_environment
from jointdep_core.world_io import builtin_names, load_world, parse_world, world_to_dict, world_to_yaml
from jointdep_core.world_types import JOINT_TYPES, FeedbackRange, Joint, Lock, World, WorldError

__all__ = [
    'JOINT_TYPES', 'FeedbackRange', 'Joint', 'Lock', 'World', 'WorldError',
    'builtin_names', 'load_world', 'parse_world', 'random_environment', 'resolve_world', 'world_to_dict',
    'world_to_yaml',
]


def resolve_world(source: str) -> World:
    """A built-in world, a world file, or `random_SEED` for a seeded random environment (Sec. IV-B)."""
    match = re.fullmatch(r'random_(\d+)', source)
    if match and not Path(source).exists():
        return random_environment(int(match.group(1)))
    return load_world(source)
