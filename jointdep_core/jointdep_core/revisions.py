"""Revisions of a published state (a belief, segment borders, progress): increasing also across restarts."""

from __future__ import annotations

import json
import time
from pathlib import Path

from jointdep_core.observation_log import ObservationLogError, replace_durably

__all__ = ['REVISION_BLOCK', 'Revisions', 'revision_path']

REVISION_BLOCK = 1000


def revision_path(path: str | Path) -> Path:
    """The revision record next to a log: `<log>.revision`."""
    log = Path(path)
    return log.with_name(log.name + '.revision')


class Revisions:
    """The revisions of a published state (a belief of its log, segment borders, progress): increasing across
    restarts of the node that publishes them.

    The record next to the file reserves revisions a block (REVISION_BLOCK) at a time, written durably
    before the first of the block is handed out; a restart starts above the reserved ones. So every
    revision is higher than any handed out before for the same file, at one fsync per block. Without
    a file (None) they follow the wall clock (ns since the epoch, at least one more each time): above
    those of an earlier run too, unless the clock was set back.
    """

    def __init__(self, path: str | Path | None) -> None:
        self._record = revision_path(Path(path).expanduser()) if path is not None else None
        self.last = self._read()
        self._reserved = self.last

    def _read(self) -> int:
        """The reserved revision of the record, 0 without one; ObservationLogError for a bad record."""
        if self._record is None or not self._record.exists():
            return 0
        try:
            reserved = json.loads(self._record.read_text(encoding='utf-8'))['reserved']
        except (OSError, UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError) as exc:
            raise ObservationLogError(f'{self._record}: not a revision record of an observation log: {exc}; '
                                      'remove it to count revisions from 1 again') from exc
        if not isinstance(reserved, int) or isinstance(reserved, bool) or reserved < 0:
            raise ObservationLogError(f'{self._record}: "reserved" must be a whole number >= 0, not {reserved!r}')
        return reserved

    def next(self) -> int:
        """The next revision (reserving a new block first when the reserved ones are used up)."""
        if self._record is None:
            self.last = max(self.last + 1, time.time_ns())
            return self.last
        if self.last >= self._reserved:
            self._reserved = self.last + REVISION_BLOCK
            replace_durably(self._record, {'reserved': self._reserved}, 'the revision record')
        self.last += 1
        return self.last
