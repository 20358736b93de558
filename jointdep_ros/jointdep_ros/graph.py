"""The node graph as child processes (what a launch file does): start with parameters, watch, stop cleanly."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from jointdep_ros.cli.run import find_executable
from jointdep_ros.errors import ExploreError

__all__ = ['Child', 'ProcessGraph', 'ros_arguments']


def ros_arguments(parameters: Mapping[str, Any]) -> list[str]:
    """`--ros-args -p name:=value ...` for the parameters (booleans as true/false)."""
    args = ['--ros-args']
    for name, value in parameters.items():
        text = ('true' if value else 'false') if isinstance(value, bool) else str(value)
        args += ['-p', f'{name}:={text}']
    return args


@dataclass
class Child:
    """One started node: its name, process and log file (None when it writes to this terminal)."""

    name: str
    process: subprocess.Popen[bytes]
    log: Path | None

    def tail(self, characters: int = 3000) -> str:
        """The end of the child's log."""
        if self.log is None or not self.log.exists():
            return ''
        return self.log.read_text(errors='replace')[-characters:]


class ProcessGraph:
    """Children in their own sessions, so Ctrl-C reaches only this process, which then stops them in order."""

    def __init__(self, log_dir: Path, env: Mapping[str, str] | None = None) -> None:
        self.log_dir = log_dir
        self.env = dict(os.environ if env is None else env)
        self.children: list[Child] = []

    def start(self, package: str, executable: str, parameters: Mapping[str, Any], *,
              terminal: bool = False) -> Child:
        """Start `executable` of `package`; with `terminal` it shares this process's stdin and stdout."""
        try:
            path = find_executable(package, executable)
        except LookupError as exc:
            raise ExploreError(str(exc)) from exc
        args = [str(path), *ros_arguments(parameters)]
        log: Path | None = None
        out: IO[bytes] | None = None
        if not terminal:
            log = self.log_dir / f'{executable}.log'
            out = log.open('wb')
        try:
            process = subprocess.Popen(args, stdin=None if terminal else subprocess.DEVNULL, stdout=out,
                                       stderr=subprocess.STDOUT if out is not None else None, env=self.env,
                                       start_new_session=True)
        except OSError as exc:
            raise ExploreError(f'cannot start {path}: {exc}') from exc
        finally:
            if out is not None:
                out.close()
        child = Child(executable, process, log)
        self.children.append(child)
        return child

    def exited(self) -> list[Child]:
        """Children that have ended."""
        return [child for child in self.children if child.process.poll() is not None]

    def stop_all(self, timeout: float = 10.0) -> dict[str, int]:
        """SIGINT to every running child (newest first), SIGKILL to those still running after `timeout`."""
        for child in reversed(self.children):
            _signal(child.process, signal.SIGINT)
        deadline = time.monotonic() + timeout
        for child in self.children:
            try:
                child.process.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                _signal(child.process, signal.SIGKILL)
                child.process.wait()
        return {child.name: child.process.returncode for child in self.children}


def _signal(process: subprocess.Popen[bytes], signum: int) -> None:
    if process.poll() is not None:
        return
    try:
        os.killpg(process.pid, signum)
    except ProcessLookupError:
        pass
