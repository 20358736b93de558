"""Waiting for observable state instead of sleeping: a log line, a repeated publish until a node reports it.

Tests never sleep a fixed time and then assume a message arrived: they wait until the receiving
side shows it did (its latched readiness, a service answer, a feedback value, a log line), with a
generous limit that only matters when the test fails.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable
from typing import Any

from jointdep_node.readiness import ReadinessWatch

__all__ = ['publish_until', 'publish_until_ready', 'wait_for_log']

# Generous limits: on a loaded 2-core machine DDS discovery alone can take seconds.
DEFAULT_TIMEOUT = 30.0


def wait_for_log(output: Callable[[], str], pattern: str, timeout: float = DEFAULT_TIMEOUT, *,
                 spin: Callable[[Callable[[], bool], float], bool] | None = None,
                 after: int = 0) -> re.Match[str]:
    """The first match of regex `pattern` in `output()` (from character `after` on) within `timeout`.

    `spin` is how to wait (e.g. a RosProbe's `spin_until`, so the probe keeps serving meanwhile);
    by default plain polling. Raises AssertionError with the output's tail when nothing matched.
    """
    compiled = re.compile(pattern)
    found: list[re.Match[str]] = []

    def matched() -> bool:
        match = compiled.search(output(), after)
        if match is not None:
            found[:] = [match]
        return match is not None

    if spin is None:
        deadline = time.monotonic() + timeout
        while not matched() and time.monotonic() < deadline:
            time.sleep(0.05)
    else:
        spin(matched, timeout)
    if not found and not matched():
        raise AssertionError(f'no {pattern!r} within {timeout:g} s in:\n{output()[-3000:]}')
    return found[0]


def publish_until(probe: Any, publish: Callable[[], None], seen: Callable[[], object],
                  timeout: float = DEFAULT_TIMEOUT, period: float = 0.1) -> None:
    """Call `publish()` every `period` seconds, spinning `probe` in between, until `seen()` is true.

    For volatile or best-effort topics, where a single message may go out before the subscriber
    has matched: the receiver's own report (`seen`) is the proof of delivery.
    """
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        publish()
        if probe.spin_until(lambda: bool(seen()), period):
            return
    if not seen():
        raise AssertionError(f'not seen after publishing for {timeout:g} s')


def publish_until_ready(probe: Any, publish: Callable[[], None], node: str, timeout: float = DEFAULT_TIMEOUT) -> None:
    """`publish_until` the node `node` (its name relative to `probe`'s namespace) says it is ready on its latched
    ~/ready (jointdep_node.readiness)."""
    watch = ReadinessWatch(probe.node, [node])
    try:
        publish_until(probe, publish, lambda: watch.ready, timeout)
    finally:
        watch.close()
