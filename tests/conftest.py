"""Shared fixtures: an isolated ROS environment per test and processes that are always stopped."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def ros_env(monkeypatch: pytest.MonkeyPatch) -> dict[str, str]:
    """A fresh random ROS_DOMAIN_ID on loopback for this test, also set in this process."""
    domain = str(random.SystemRandom().randint(1, 100))
    monkeypatch.setenv('ROS_DOMAIN_ID', domain)
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    monkeypatch.setenv('PYTHONUNBUFFERED', '1')
    return dict(os.environ)


class ProcessGroup:
    """Start child processes with logs in a temporary folder; stop them all on teardown."""

    def __init__(self, log_dir: Path, env: dict[str, str]) -> None:
        self.log_dir = log_dir
        self.env = env
        self.procs: list[tuple[subprocess.Popen[bytes], Path]] = []

    def start(self, args: Sequence[str], *, name: str | None = None, stdin: Any = None,
              env: dict[str, str] | None = None) -> subprocess.Popen[bytes]:
        """Start `args` (stdout and stderr to `<name>.log`) in its own process group."""
        label = name or Path(args[0]).name
        log = self.log_dir / f'{label}-{len(self.procs)}.log'
        handle = log.open('wb')
        proc = subprocess.Popen(list(args), stdout=handle, stderr=subprocess.STDOUT, stdin=stdin,
                                env=env or self.env, start_new_session=True)
        self.procs.append((proc, log))
        return proc

    def output(self, proc: subprocess.Popen[bytes]) -> str:
        """Everything the process has written so far."""
        for candidate, log in self.procs:
            if candidate is proc:
                return log.read_text(errors='replace')
        raise KeyError(proc)

    def stop(self, proc: subprocess.Popen[bytes], timeout: float = 10.0) -> int:
        """SIGINT, then SIGKILL after `timeout`; returns the exit code."""
        if proc.poll() is None:
            try:
                os.killpg(proc.pid, signal.SIGINT)
            except ProcessLookupError:
                pass
            try:
                proc.wait(timeout)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        return proc.returncode

    def stop_all(self) -> None:
        """Stop every process started, newest first."""
        for proc, _ in reversed(self.procs):
            self.stop(proc)


@pytest.fixture
def processes(tmp_path: Path, ros_env: dict[str, str],
              request: pytest.FixtureRequest) -> Iterator[ProcessGroup]:
    """Processes on this test's ROS domain; their logs are printed if the test fails."""
    group = ProcessGroup(tmp_path, ros_env)
    try:
        yield group
    finally:
        group.stop_all()
        report = getattr(request.node, 'rep_call', None)
        if report is not None and report.failed:
            for proc, log in group.procs:
                sys.stderr.write(f'\n--- {" ".join(proc.args)} (rc={proc.returncode})\n')
                sys.stderr.write(log.read_text(errors='replace')[-4000:])


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Iterator[None]:
    """Keep the call report on the item so fixtures can tell whether the test failed."""
    outcome = yield
    report = outcome.get_result()
    if report.when == 'call':
        item.rep_call = report  # type: ignore[attr-defined]


def wait_until(predicate: Any, timeout: float, interval: float = 0.05) -> bool:
    """Poll `predicate` until it is true or `timeout` seconds have passed."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(interval)
    return bool(predicate())
