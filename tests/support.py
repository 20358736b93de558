"""Helpers for tests that start processes: a process group that always stops, and polling."""

from __future__ import annotations

import subprocess
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from jointdep_node import processes
from jointdep_node.context import PrivateNode
from jointdep_node.domains import claim_domain as claim_domain_of
from jointdep_node.handshake import RESEND_PERIOD, Handshake


class ProcessGroup(processes.ProcessGroup):
    """The project's process group with the tests' shorthand: `start` returns the Popen, logs by process."""

    def start(self, args: Sequence[str], *, name: str | None = None, stdin: Any = None,  # type: ignore[override]
              env: dict[str, str] | None = None, terminal: bool = False) -> subprocess.Popen[bytes]:
        """Start `args` (stdout and stderr to `<name>.log`) in its own session, tied to this process."""
        return super().start(args, name=name, stdin=stdin, env=env, terminal=terminal).process

    def _child(self, proc: subprocess.Popen[bytes]) -> processes.Child:
        for child in self.children:
            if child.process is proc:
                return child
        raise KeyError(proc)

    def output(self, proc: subprocess.Popen[bytes]) -> str:  # type: ignore[override]
        """Everything the process has written so far."""
        return self._child(proc).output()

    def stop(self, proc: subprocess.Popen[bytes], timeout: float = 10.0) -> int:  # type: ignore[override]
        """SIGINT, then SIGKILL after `timeout`; returns the exit code."""
        return super().stop(self._child(proc), timeout)

    @property
    def procs(self) -> list[tuple[subprocess.Popen[bytes], Path]]:
        """(process, log) of every child started."""
        return [(child.process, child.log) for child in self.children if child.log is not None]


DOMAINS = range(1, 233)      # the ROS domain ids whose DDS ports fit the default port mapping


def claim_domain() -> tuple[int, int]:
    """A random ROS domain id no other test (or replay) on this machine holds, and the locked descriptor holding it."""
    return claim_domain_of(DOMAINS)


def wait_until(predicate: Any, timeout: float, interval: float = 0.05) -> bool:
    """Poll `predicate` until it is true or `timeout` seconds have passed."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(interval)
    return bool(predicate())


def first_answer(send: Any, wait: Callable[[Callable[[], bool], float], bool], timeout: float,
                 what: str = 'answer') -> tuple[Any, list[Any]]:
    """Call `send()` (it returns a future) again every RESEND_PERIOD until one future is done: that one and all.

    A server may drop its response to a client whose reader it has not matched yet (Fast DDS: "failed to
    send response (timeout)"), which the client's wait_for_service cannot see (jointdep_node.handshake).

    `wait(predicate, seconds)` handles callbacks until the predicate holds (a probe's spin, or a poll while
    other threads spin). Only for requests a server may serve twice without harm; TimeoutError naming
    `what` after `timeout` s.
    """
    deadline = time.monotonic() + timeout
    futures: list[Any] = []
    while True:
        futures.append(send())
        left = deadline - time.monotonic()
        if wait(lambda: any(f.done() for f in futures), min(RESEND_PERIOD, max(0.0, left))) or left <= RESEND_PERIOD:
            break
    done = next((f for f in futures if f.done()), None)
    if done is None:
        raise TimeoutError(f'no {what} within {timeout:g} s ({len(futures)} requests sent)')
    return done, futures


class RosProbe(PrivateNode):
    """A node in the test process on the test's domain, with a private context and executor."""

    def first_answer(self, send: Any, timeout: float, what: str = 'answer') -> tuple[Any, list[Any]]:
        """`first_answer` with this probe's executor handling the callbacks."""
        return first_answer(send, self.spin_until, timeout, what)

    def goal_responses_reach(self, client: Any, timeout: float) -> None:
        """Send MoveJoints goals the server turns down without acting on them until one is answered
        (Handshake): the first real goal's response is then not the one a fresh client may lose."""
        self._handshake(Handshake.for_goals(client), timeout)

    def responses_reach(self, client: Any, timeout: float) -> None:
        """As goal_responses_reach, for a QueryLockingState service (requests naming no joint)."""
        self._handshake(Handshake.for_requests(client), timeout)

    def _handshake(self, handshake: Handshake, timeout: float) -> None:
        if not self.spin_until(handshake.answered, timeout):
            raise TimeoutError(f'none of {handshake.sent} refused requests answered within {timeout:g} s')

    def call(self, client: Any, request: Any, timeout: float) -> Any:
        """The answer to an idempotent service request (sent again until answered); the other copies withdrawn."""
        done, futures = self.first_answer(lambda: client.call_async(request), timeout)
        for future in futures:
            if future is not done:
                client.remove_pending_request(future)
        return done.result()
