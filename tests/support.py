"""Helpers for tests that start processes: a process group that always stops, and polling."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any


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


def wait_until(predicate: Any, timeout: float, interval: float = 0.05) -> bool:
    """Poll `predicate` until it is true or `timeout` seconds have passed."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(interval)
    return bool(predicate())


class RosProbe:
    """A node in the test process on the test's domain, with a private context and executor."""

    def __init__(self, name: str) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, predicate: Any, timeout: float) -> bool:
        """Process callbacks until `predicate()` is true or `timeout` seconds have passed."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.02)
        return bool(predicate())

    def wait_future(self, future: Any, timeout: float) -> Any:
        """Spin until an rclpy future is done and return its result; TimeoutError if it is not."""
        if not self.spin_until(future.done, timeout):
            raise TimeoutError(f'no answer within {timeout} s')
        return future.result()

    def close(self) -> None:
        """Destroy the node and shut the private context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()
