"""The world API in one import: world types, loading and validation, built-ins, random environments."""

import re
from pathlib import Path

from jointdep_core.lockbox import lockbox, parse_lockbox_name
from jointdep_core.random_env import random_environment
from jointdep_core.world_io import builtin_names, load_world, parse_world, world_to_dict, world_to_yaml
from jointdep_core.world_types import JOINT_TYPES, FeedbackRange, Joint, Lock, World, WorldError

__all__ = [
    'JOINT_TYPES', 'FeedbackRange', 'Joint', 'Lock', 'World', 'WorldError',
    'builtin_names', 'load_world', 'parse_world', 'random_environment', 'resolve_world', 'world_to_dict',
    'world_to_yaml',
]


def resolve_world(source: str) -> World:
    """A built-in world, a world file, `random_SEED` for a seeded random environment (Sec. IV-B), or a
    random lockbox `lockbox_SEED[_JOINTS[_TOPOLOGY_LAYOUT]]` (jointdep_core.lockbox)."""
    if not Path(source).exists():
        match = re.fullmatch(r'random_(\d+)', source)
        if match:
            return random_environment(int(match.group(1)))
        spec = parse_lockbox_name(source)
        if spec is not None:
            return lockbox(spec)
    return load_world(source)
