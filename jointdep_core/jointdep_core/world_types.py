"""Types of the mechanism a robot explores: joints, their limits and resistance, the locks between them."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from jointdep_core.errors import JointdepError
from jointdep_core.hypotheses import format_candidate

__all__ = ['JOINT_TYPES', 'FeedbackRange', 'Grasp', 'Joint', 'Lock', 'World', 'WorldError']

JOINT_TYPES = ('revolute', 'prismatic')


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


