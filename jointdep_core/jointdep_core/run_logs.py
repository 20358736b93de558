"""Which observation log a run writes: a new one per run by default, an existing one only when asked to resume.

A new log is `observations-YYYYmmdd-HHMMSS.jsonl` (local time) in the run's folder, so runs in one
folder never continue each other by accident; resuming without naming a log takes the newest of
these.
"""

from __future__ import annotations

import re
from datetime import datetime
from pathlib import Path

from jointdep_core.observation_log import ObservationLogError, holds_observations

__all__ = ['choose_log', 'fresh_log', 'newest_log']

_STAMP = '%Y%m%d-%H%M%S'
_FRESH = re.compile(r'observations-(\d{8}-\d{6})(?:-(\d+))?\.jsonl')


def fresh_log(folder: Path, now: datetime | None = None) -> Path:
    """`folder/observations-<now>.jsonl`, or `...-2.jsonl`, `-3`, ... when a run of the same second took it."""
    stamp = (now or datetime.now()).strftime(_STAMP)
    candidate = folder / f'observations-{stamp}.jsonl'
    number = 2
    while candidate.exists():
        candidate = folder / f'observations-{stamp}-{number}.jsonl'
        number += 1
    return candidate


def newest_log(folder: Path) -> Path | None:
    """The newest log `fresh_log` named in `folder` (by its time stamp and number), None if there is none."""
    found = [(match[1], int(match[2] or 1), path) for path in folder.glob('observations-*.jsonl')
             if (match := _FRESH.fullmatch(path.name)) is not None]
    return max(found)[2] if found else None


def choose_log(given: Path | None, *, resume: bool, folder: Path, log_option: str = '--log',
               resume_option: str = '--resume') -> Path:
    """The log a run writes; ObservationLogError when the choice would mix or lose an exploration.

    Without `resume`: `given`, which must hold no observations yet, or a fresh log in `folder`. With
    `resume`: `given`, or the newest log in `folder`, which must hold observations. The options
    named in the messages are the caller's (`--log` / `log:=`).
    """
    if not resume:
        if given is None:
            return fresh_log(folder)
        if holds_observations(given):
            raise ObservationLogError(
                f'{given} already holds an exploration: {resume_option} continues it; for a new exploration give '
                f'another {log_option}, or none (a new one is made)')
        return given
    chosen = given if given is not None else newest_log(folder)
    if chosen is None:
        raise ObservationLogError(f'{resume_option}: no observation log in {folder} to continue; name the log with '
                                  f'{log_option}')
    if not holds_observations(chosen):
        raise ObservationLogError(f'{resume_option}: {chosen} holds no observations to continue; leave out '
                                  f'{resume_option} for a new exploration')
    return chosen
