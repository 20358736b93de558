"""Random environments of Tab. II objects with random lock parameters (paper Sec. IV-B), seeded."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from jointdep_core.world_io import load_world
from jointdep_core.world_types import FeedbackRange, Joint, Lock, World, WorldError

__all__ = ['TABLE_II', 'random_environment']

TABLE_II = ('cupboard_with_handle', 'cupboard_with_lock', 'drawer_with_handle', 'drawer_with_lock')
SPACING = 1.2            # distance between neighbouring objects along the wall [m]
KEY_WINDOW = math.radians(20.0)
KEY_MARGIN = math.radians(5.0)
HANDLE_WINDOW = (math.radians(5.0), math.radians(10.0))


def random_environment(seed: int, objects: int = 3) -> World:
    """`objects` Tab. II objects (distinct while there are enough kinds) side by side, named f'random_{seed}'.

    Joints are named after their role and object number (`door1`, `key1`, `drawer2`, `handle2`); a key
    unlocks in a 20 degree window somewhere inside its range, a handle in its last 5-10 degrees at the
    upper or the lower limit; the feedback range of the master is its free window.
    """
    if isinstance(objects, bool) or not isinstance(objects, int) or objects < 1:
        raise WorldError(f'random_{seed}: objects: need a positive integer, got {objects!r}')
    rng = np.random.default_rng(seed)
    kinds = rng.choice(len(TABLE_II), size=objects, replace=objects > len(TABLE_II))
    joints: list[Joint] = []
    locks: list[Lock] = []
    for number, kind in enumerate(kinds, start=1):
        shift = SPACING * (number - 1) - SPACING * (objects - 1) / 2.0
        part_joints, part_lock = _place(load_world(TABLE_II[int(kind)]), number, shift, rng)
        joints += part_joints
        locks.append(part_lock)
    return World(f'random_{seed}', tuple(joints), tuple(locks))


def _place(template: World, number: int, shift: float, rng: np.random.Generator) -> tuple[list[Joint], Lock]:
    """Copy of the one-lock template renamed with `number`, moved `shift` metres along y, lock randomised."""
    (lock,) = template.locks
    master = template.joint(lock.master)
    if lock.master.startswith('key'):
        start = rng.uniform(master.lower + KEY_MARGIN, master.upper - KEY_MARGIN - KEY_WINDOW)
        window = (round(start, 4), round(start + KEY_WINDOW, 4))
    else:
        width = rng.uniform(*HANDLE_WINDOW)
        at_upper = bool(rng.integers(2))
        window = ((round(master.upper - width, 4), master.upper) if at_upper
                  else (master.lower, round(master.lower + width, 4)))
    friction = master.feedback[0].friction
    obj = f'{template.name}_{number}'
    joints = []
    for joint in template.joints:
        x, y, z = joint.position
        joints.append(replace(
            joint, name=f'{joint.name}{number}', object=obj, position=(x, round(y + shift, 4), z),
            parent=None if joint.parent is None else f'{joint.parent}{number}',
            feedback=(FeedbackRange(window[0], window[1], friction),) if joint.name == lock.master
            else joint.feedback))
    return joints, Lock(f'{lock.slave}{number}', f'{lock.master}{number}', (window,))
