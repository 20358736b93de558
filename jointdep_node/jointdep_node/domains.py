"""ROS domain ids claimed on this machine: a lock file per id, so side-by-side runs never share a domain."""

from __future__ import annotations

import fcntl
import os
import random
import tempfile

__all__ = ['claim_domain']


def claim_domain(domains: range) -> tuple[int, int]:
    """A random id of `domains` that no other process on this machine holds, and the locked descriptor holding it.

    Replays on a private domain, and test suites running side by side, would otherwise meet on the same id and
    take each other's messages; the lock lasts until the descriptor is closed or the process ends.
    """
    candidates = list(domains)
    random.SystemRandom().shuffle(candidates)
    for domain in candidates:
        fd = os.open(os.path.join(tempfile.gettempdir(), f'jointdep-ros-domain-{domain}.lock'),
                     os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            continue
        return domain, fd
    raise RuntimeError(f'every ROS domain id in {domains.start}..{domains.stop - 1} is held by another process')
