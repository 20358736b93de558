"""The values of D^j: independence, a single master or an unordered pair of masters, and their names."""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from jointdep_core.errors import JointdepError

__all__ = ['INDEPENDENT', 'MAX_MASTERS', 'SEPARATOR', 'HypothesisError', 'Hypotheses', 'format_candidate',
           'parse_candidate']

INDEPENDENT = 'independent'
SEPARATOR = '+'
MAX_MASTERS = 2          # the largest master set the model represents (1 = the paper's model)


class HypothesisError(JointdepError):
    """A master-set setting or a candidate name does not fit the joints."""


def format_candidate(masters: Collection[str] | str | None, names: Sequence[str]) -> str:
    """The candidate name of a master set: 'independent', a joint name, or names in `names` order joined by '+'."""
    if masters is None:
        return INDEPENDENT
    members = {masters} if isinstance(masters, str) else set(masters)
    if not members:
        return INDEPENDENT
    unknown = sorted(members - set(names))
    if unknown:
        raise HypothesisError(f'master set: unknown joint {unknown[0]!r}; known joints: {", ".join(names)}')
    return SEPARATOR.join(name for name in names if name in members)


def parse_candidate(label: str) -> frozenset[str] | None:
    """The master set a candidate name stands for, None for 'independent'."""
    if label == INDEPENDENT:
        return None
    members = label.split(SEPARATOR)
    if not all(members) or len(set(members)) != len(members):
        raise HypothesisError(f'candidate: {label!r} is not a joint name, names joined by {SEPARATOR!r}, '
                              f'or {INDEPENDENT!r}')
    return frozenset(members)


@dataclass(frozen=True)
class Hypotheses:
    """The hypothesis columns shared by every D^j: each joint as single master, then pairs, then independence.

    Single-master columns are the joints in `names` order (column i: master i), pair columns the
    pairs (a, b), a < b, in lexicographic order; the last column is independence. A row j gives zero
    prior to the columns that contain j, so every row has the same layout.
    """

    names: tuple[str, ...]
    max_masters: int
    pairs: NDArray[np.intp] = field(init=False, repr=False, compare=False)
    _containing: tuple[NDArray[np.intp], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        """Check the setting and lay out the pair columns."""
        if isinstance(self.max_masters, bool) or self.max_masters not in range(1, MAX_MASTERS + 1):
            raise HypothesisError(f'max_masters: must be 1 (the paper) or 2, got {self.max_masters!r}')
        if self.max_masters > 1:
            bad = [name for name in self.names if SEPARATOR in name or name == INDEPENDENT]
            if bad:
                raise HypothesisError(f'joint name {bad[0]!r}: a master set name joins names with {SEPARATOR!r}, '
                                      f'so no joint may contain it or be called {INDEPENDENT!r}')
        count = len(self.names) if self.max_masters > 1 else 0
        first, second = np.triu_indices(count, k=1)
        object.__setattr__(self, 'pairs', np.stack([first, second], axis=1).astype(np.intp).reshape(-1, 2))
        # `containing` is asked for every joint in every decision: laid out once, read-only
        containing = []
        for joint in range(len(self.names)):
            columns = np.append(joint, len(self.names) + np.flatnonzero(np.any(self.pairs == joint, axis=1)))
            columns.flags.writeable = False
            containing.append(columns)
        object.__setattr__(self, '_containing', tuple(containing))

    @property
    def count(self) -> int:
        """Number of columns."""
        return len(self.names) + self.pairs.shape[0] + 1

    @property
    def independent(self) -> int:
        """Column of independence (the last)."""
        return self.count - 1

    def members(self, column: int) -> tuple[int, ...]:
        """Joint indices of the master set of `column` (empty for independence)."""
        singles = len(self.names)
        if column < singles:
            return (column,)
        if column < self.independent:
            return tuple(int(member) for member in self.pairs[column - singles])
        return ()

    def label(self, column: int) -> str:
        """Candidate name of `column`."""
        return format_candidate([self.names[member] for member in self.members(column)], self.names)

    def labels(self) -> tuple[str, ...]:
        """Candidate names of every column, column order."""
        return tuple(self.label(column) for column in range(self.count))

    def possible(self, joint: int) -> NDArray[np.bool_]:
        """Columns that can be the dependency of `joint`: every master set without `joint` itself."""
        mask = np.ones(self.count, dtype=bool)
        mask[joint] = False
        mask[len(self.names):self.independent] = ~np.any(self.pairs == joint, axis=1)
        return mask

    def containing(self, joint: int) -> NDArray[np.intp]:
        """Columns whose master set contains `joint`: its single-master column, then its pairs."""
        return self._containing[joint]

    def pairs_without(self, joint: int) -> NDArray[np.intp]:
        """Indices (into `pairs`) of the pairs that do not contain `joint`."""
        return np.flatnonzero(~np.any(self.pairs == joint, axis=1))
