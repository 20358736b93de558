"""Types of the mechanism a robot explores: joints, their limits and resistance, the locks between them."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from jointdep_core.errors import JointdepError
from jointdep_core.hypotheses import INDEPENDENT, SEPARATOR, format_candidate

__all__ = ['JOINT_TYPES', 'MAX_COORDINATE', 'MAX_FEEDBACK_RANGES', 'MAX_FREE_RANGES', 'MAX_FRICTION', 'MAX_JOINTS',
           'MAX_LOCKS', 'MAX_NAME_LENGTH', 'MAX_SPAN', 'FeedbackRange', 'Grasp', 'Joint', 'Lock', 'World',
           'WorldError', 'check_grasp', 'check_joint_type', 'check_known_joint',
           'check_world']

JOINT_TYPES = ('revolute', 'prismatic')

# Bounds of a world (docs/world-format.md lists them). Beyond them a value is a typo or junk, not furniture,
# and would stall or crash the nodes (a 1e308 m drawer has no bins the belief could hold).
MAX_JOINTS = 64                          # joints per world
MAX_LOCKS = 256                          # locks per world
MAX_FEEDBACK_RANGES = 256                # feedback ranges per joint (a raster every 5 degrees over 3.5 turns)
MAX_FREE_RANGES = 64                     # free_when ranges per lock
MAX_NAME_LENGTH = 64                     # characters of a world or joint name
MAX_SPAN = {'revolute': 8.0 * math.pi,   # 4 turns [rad]: 1,440 bins of 1 degree
            'prismatic': 5.0}            # [m]: 1,000 bins of 5 mm; each limit lies within +-MAX_SPAN too
MAX_COORDINATE = 100.0                   # |x|, |y|, |z| of a joint's or the grasp's position [m]
MAX_FRICTION = 1000.0                    # base or feedback resistance [N | N m]
UNITS = {'revolute': 'rad', 'prismatic': 'm'}


class WorldError(JointdepError):
    """A world file or world query is wrong; the message reads `source: key.path: problem`."""


@dataclass(frozen=True)
class FeedbackRange:
    """A range [lower, upper] of a joint where its resistance is `friction` instead of the base one."""

    lower: float
    upper: float
    friction: float


@dataclass(frozen=True)
class Joint:
    """One joint of the furniture with limits [rad | m], placement and resistance [N | N m]."""

    name: str
    type: str
    lower: float
    upper: float
    position: tuple[float, float, float]
    axis: tuple[float, float, float]
    object: str
    parent: str | None
    friction: float
    feedback: tuple[FeedbackRange, ...] = ()

    def friction_at(self, q: float | NDArray[np.float64]) -> float | NDArray[np.float64]:
        """Resistance at position(s) q: the last feedback range holding q wins, else the base friction."""
        positions = np.asarray(q, dtype=np.float64)
        result = np.full(positions.shape, self.friction)
        for band in self.feedback:
            result = np.where((positions >= band.lower) & (positions <= band.upper), band.friction, result)
        if result.ndim == 0:
            return float(result)
        return result


@dataclass(frozen=True)
class Lock:
    """The slave can move only while the master is inside one of the `free_when` ranges."""

    slave: str
    master: str
    free_when: tuple[tuple[float, float], ...]

    def is_free(self, master_position: float) -> bool:
        """Whether the master's position lets the slave move (range ends included)."""
        return any(lower <= master_position <= upper for lower, upper in self.free_when)


@dataclass(frozen=True)
class Grasp:
    """Where a robot's gripper holds the furniture: on the moving part of `joint`, its tool frame at `position`.

    `position` [m] is the tool frame's origin in the world when all joints are at their lower limit
    (like a joint's `position`); `approach` the unit direction the gripper points along (its x axis,
    into the part); `up` a unit direction orthogonal to it, the gripper's z axis (its palm normal).
    """

    joint: str
    position: tuple[float, float, float]
    approach: tuple[float, float, float]
    up: tuple[float, float, float]


@dataclass(frozen=True)
class World:
    """A validated world: joints in file order, the locks between them, and where a robot holds it (optional)."""

    name: str
    joints: tuple[Joint, ...]
    locks: tuple[Lock, ...]
    grasp: Grasp | None = None

    def __post_init__(self) -> None:
        """Refuse what no loader or generator may build: values out of bounds, locks that can never open."""
        check_world(self.name, self.joints, self.locks, self.name)
        if self.grasp is not None:
            check_grasp(self.grasp, self.joints, self.name)

    @property
    def names(self) -> tuple[str, ...]:
        """Joint names in file order."""
        return tuple(joint.name for joint in self.joints)

    def index(self, name: str) -> int:
        """Position of a joint in file order."""
        try:
            return self.names.index(name)
        except ValueError:
            raise WorldError(
                f'{self.name}: joints.{name}: unknown joint; known joints: {", ".join(self.names)}'
            ) from None

    def joint(self, name: str) -> Joint:
        """The joint called `name`."""
        return self.joints[self.index(name)]

    @property
    def lower(self) -> NDArray[np.float64]:
        """Lower limits, file order."""
        return np.array([joint.lower for joint in self.joints], dtype=np.float64)

    @property
    def upper(self) -> NDArray[np.float64]:
        """Upper limits, file order."""
        return np.array([joint.upper for joint in self.joints], dtype=np.float64)

    def truth(self) -> dict[str, frozenset[str] | None]:
        """Each joint's master set (the masters of every lock naming it as slave), None when it is independent."""
        masters: dict[str, set[str]] = {name: set() for name in self.names}
        for lock in self.locks:
            masters[lock.slave].add(lock.master)
        return {name: frozenset(members) if members else None for name, members in masters.items()}

    def truth_labels(self) -> dict[str, str]:
        """`truth` as belief candidate names: 'independent', a master's name, or masters in file order joined by '+'."""
        return {name: format_candidate(members, self.names) for name, members in self.truth().items()}

    def is_locked(self, joint: str, config: Mapping[str, float]) -> bool:
        """Whether some lock on `joint` has its master outside all of its free ranges at `config`."""
        self.index(joint)
        for lock in self.locks:
            if lock.slave != joint:
                continue
            if lock.master not in config:
                raise WorldError(
                    f'{self.name}: configuration: lacks the position of {lock.master!r}, '
                    f'the master of {joint!r}')
            if not lock.is_free(float(config[lock.master])):
                return True
        return False

    def objects(self) -> dict[str, tuple[str, ...]]:
        """Furniture piece -> its joint names, file order."""
        groups: dict[str, list[str]] = {}
        for joint in self.joints:
            groups.setdefault(joint.object, []).append(joint.name)
        return {name: tuple(members) for name, members in groups.items()}


def check_world(name: str, joints: Sequence[Joint], locks: Sequence[Lock], source: str) -> None:
    """WorldError `source: key.path: problem` for the first name, joint or lock out of bounds or inconsistent."""
    _check_name(name, source, 'name')
    if not joints:
        raise WorldError(f'{source}: joints: a world needs at least one joint')
    if len(joints) > MAX_JOINTS:
        raise WorldError(f'{source}: joints: {len(joints)} joints, at most {MAX_JOINTS} allowed')
    names: set[str] = set()
    for joint in joints:
        if joint.name in names:
            raise WorldError(f'{source}: joints.{joint.name}: a second joint of that name')
        names.add(joint.name)
        _check_joint(joint, source)
    by_name = {joint.name: joint for joint in joints}
    if len(locks) > MAX_LOCKS:
        raise WorldError(f'{source}: locks: {len(locks)} locks, at most {MAX_LOCKS} allowed')
    pairs: set[tuple[str, str]] = set()
    for index, lock in enumerate(locks):
        _check_lock(f'locks[{index}]', lock, by_name, source)
        if (lock.slave, lock.master) in pairs:
            raise WorldError(f'{source}: locks[{index}]: a second lock of {lock.slave!r} by {lock.master!r}')
        pairs.add((lock.slave, lock.master))
    cycle = _stuck_cycle(joints, locks)
    if cycle:
        chain = ' <- '.join((*cycle, cycle[0]))
        raise WorldError(f'{source}: locks: the cycle {chain} can never open: with every joint at its lower '
                         'limit each joint of it is locked by the next, so none of them can ever move (let one '
                         'of them be free while its master is at its lower limit)')


def check_grasp(grasp: Grasp, joints: Sequence[Joint], source: str) -> None:
    """WorldError unless the grasp holds a joint of `joints` at a place within the bounds."""
    check_known_joint(grasp.joint, {joint.name: joint for joint in joints}, source, 'grasp.joint')
    _check_coordinates(grasp.position, source, 'grasp.position')


def check_joint_type(kind: str, source: str, path: str) -> None:
    """WorldError unless `kind` is one of JOINT_TYPES."""
    if kind not in JOINT_TYPES:
        raise WorldError(f'{source}: {path}: {kind!r} is not one of {", ".join(JOINT_TYPES)}')


def check_known_joint(name: str, joints: Mapping[str, Joint], source: str, path: str) -> None:
    """WorldError naming the known joints unless `name` is one of `joints`."""
    if name not in joints:
        raise WorldError(f'{source}: {path}: unknown joint {name!r}; known joints: {", ".join(joints)}')


def _check_name(name: str, source: str, path: str) -> None:
    """WorldError unless `name` is a usable world or joint name (printable, not padded, not too long)."""
    if not name or len(name) > MAX_NAME_LENGTH or name != name.strip() or not name.isprintable():
        shown = repr(name if len(name) <= MAX_NAME_LENGTH else name[:MAX_NAME_LENGTH] + '...')
        raise WorldError(f'{source}: {path}: {shown} is not a name: need 1 to {MAX_NAME_LENGTH} printable '
                         'characters without leading or trailing spaces')


def _check_joint(joint: Joint, source: str) -> None:
    """Name, type, limits, placement and resistance of one joint within the bounds."""
    path = f'joints.{joint.name}'
    _check_name(joint.name, source, path)
    if joint.name == INDEPENDENT or SEPARATOR in joint.name:
        raise WorldError(f'{source}: {path}: a joint name may not be {INDEPENDENT!r} nor contain {SEPARATOR!r} '
                         '(beliefs use them for independence and for master pairs)')
    check_joint_type(joint.type, source, f'{path}.type')
    span, unit = MAX_SPAN[joint.type], UNITS[joint.type]
    for key in ('lower', 'upper'):
        value = getattr(joint, key)
        if not abs(value) <= span:
            raise WorldError(f'{source}: {path}.{key}: {value:g} {unit} is beyond the largest {joint.type} '
                             f'limit, +-{span:g} {unit}')
    if joint.lower >= joint.upper:
        raise WorldError(f'{source}: {path}.lower: lower {joint.lower} must be below upper {joint.upper}')
    if joint.upper - joint.lower > span:
        raise WorldError(f'{source}: {path}: the range [{joint.lower}, {joint.upper}] spans '
                         f'{joint.upper - joint.lower:g} {unit}, more than a {joint.type} joint may ({span:g} {unit})')
    _check_coordinates(joint.position, source, f'{path}.position')
    _check_friction(joint.friction, source, f'{path}.friction')
    if len(joint.feedback) > MAX_FEEDBACK_RANGES:
        raise WorldError(f'{source}: {path}.feedback: {len(joint.feedback)} ranges, at most '
                         f'{MAX_FEEDBACK_RANGES} allowed')
    for index, band in enumerate(joint.feedback):
        where = f'{path}.feedback[{index}]'
        if not band.lower < band.upper:
            raise WorldError(f'{source}: {where}: from {band.lower} must be below to {band.upper}')
        if band.lower < joint.lower or band.upper > joint.upper:
            raise WorldError(f'{source}: {where}: [{band.lower}, {band.upper}] lies outside the joint range '
                             f'[{joint.lower}, {joint.upper}]')
        _check_friction(band.friction, source, f'{where}.friction')


def _check_coordinates(position: Sequence[float], source: str, path: str) -> None:
    for index, value in enumerate(position):
        if not abs(value) <= MAX_COORDINATE:
            raise WorldError(f'{source}: {path}[{index}]: {value:g} m is beyond +-{MAX_COORDINATE:g} m')


def _check_friction(value: float, source: str, path: str) -> None:
    if value < 0.0:
        raise WorldError(f'{source}: {path}: must be >= 0, got {value}')
    if not value <= MAX_FRICTION:
        raise WorldError(f'{source}: {path}: {value:g} is above the largest resistance, {MAX_FRICTION:g} N or N m')


def _check_lock(path: str, lock: Lock, joints: Mapping[str, Joint], source: str) -> None:
    """Both joints known and distinct; the free ranges ordered, disjoint and inside the master's range."""
    for role, name in (('slave', lock.slave), ('master', lock.master)):
        check_known_joint(name, joints, source, f'{path}.{role}')
    if lock.slave == lock.master:
        raise WorldError(f'{source}: {path}: joint {lock.slave!r} cannot lock itself')
    if not lock.free_when:
        raise WorldError(f'{source}: {path}.free_when: expected a non-empty list of [lower, upper] ranges')
    if len(lock.free_when) > MAX_FREE_RANGES:
        raise WorldError(f'{source}: {path}.free_when: {len(lock.free_when)} ranges, at most '
                         f'{MAX_FREE_RANGES} allowed')
    master = joints[lock.master]
    for number, (low, high) in enumerate(lock.free_when):
        where = f'{path}.free_when[{number}]'
        if not low < high:
            raise WorldError(f'{source}: {where}: lower {low} must be below upper {high}')
        if low < master.lower or high > master.upper:
            raise WorldError(f'{source}: {where}: [{low}, {high}] lies outside the range '
                             f'[{master.lower}, {master.upper}] of master {lock.master!r}')
    ordered = sorted(lock.free_when)
    for (_, first_high), (second_low, _) in zip(ordered, ordered[1:]):
        if second_low <= first_high:
            raise WorldError(f'{source}: {path}.free_when: ranges overlap at {second_low}')


def _stuck_cycle(joints: Sequence[Joint], locks: Sequence[Lock]) -> tuple[str, ...]:
    """Joints that hold each other in a cycle no motion can open, from the rest configuration (all at lower).

    A joint can move once every lock holding it at rest has a master that can move (which can then be
    brought into the free range); what never gets there is held, directly or through others, by itself.
    """
    rest = {joint.name: joint.lower for joint in joints}
    holders: dict[str, list[str]] = {joint.name: [] for joint in joints}
    for lock in locks:
        if not lock.is_free(rest[lock.master]):
            holders[lock.slave].append(lock.master)
    movable: set[str] = set()
    grown = True
    while grown:
        grown = False
        for name, masters in holders.items():
            if name not in movable and all(master in movable for master in masters):
                movable.add(name)
                grown = True
    stuck = [name for name in holders if name not in movable]
    if not stuck:
        return ()
    chain = [stuck[0]]
    while True:
        following = next(master for master in holders[chain[-1]] if master not in movable)
        if following in chain:
            return tuple(chain[chain.index(following):])
        chain.append(following)
