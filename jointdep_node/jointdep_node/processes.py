"""Process groups: every node, verb and test starts and stops child processes through this one class.

Each child runs in its own session (Ctrl-C at the terminal reaches only the parent, which stops the
children in order) and gets SIGKILL from the kernel if the parent dies in any way, SIGKILL included
(Linux `PR_SET_PDEATHSIG`), so no node outlives the `jointdep` command that started it.
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from ament_index_python.packages import PackageNotFoundError, get_package_prefix, get_packages_with_prefixes

from jointdep_node.interrupts import held

__all__ = ['Child', 'ProcessGroup', 'executables', 'find_executable', 'restartable', 'ros_arguments']

_PR_SET_PDEATHSIG = 1
TRANSPORTS = 'FASTDDS_BUILTIN_TRANSPORTS'   # Fast DDS: which built-in transports a participant uses
RESTARTABLE_TRANSPORTS = 'UDPv4'            # no shared memory for a graph whose nodes may be killed and restarted


def restartable(env: Mapping[str, str]) -> dict[str, str]:
    """`env` for a graph whose nodes may be killed (or stopped) and run again: Fast DDS over UDP only.

    Over shared memory, a publisher whose queue to a killed or stopped subscriber filled up may stay unable
    to reach the node that takes that subscriber's place (eProsima/Fast-DDS#5053, #5469): the restarted node
    discovers everyone and hears nothing from that publisher. A transport the environment chose is kept.
    """
    return {TRANSPORTS: RESTARTABLE_TRANSPORTS} | dict(env)


def executables(package: str) -> list[str]:
    """Names of the executables a package installs to `<prefix>/lib/<package>/` (where `ros2 run` looks)."""
    directory = Path(get_package_prefix(package)) / 'lib' / package
    if not directory.is_dir():
        return []
    return sorted(p.name for p in directory.iterdir() if p.is_file() and os.access(p, os.X_OK))


def find_executable(package: str, executable: str) -> Path:
    """Path of `executable` of `package`; raises LookupError with a one-line message listing what exists."""
    try:
        prefix = get_package_prefix(package)
    except PackageNotFoundError:
        known = ', '.join(sorted(get_packages_with_prefixes())) or 'none'
        raise LookupError(f"package '{package}' not found; packages: {known}") from None
    names = executables(package)
    if executable not in names:
        raise LookupError(
            f"no executable '{executable}' in package '{package}' ({prefix}/lib/{package}); "
            f"executables: {', '.join(names) or 'none'}")
    return Path(prefix) / 'lib' / package / executable


def _yaml_scalar(value: Any) -> str:
    """One parameter value as rcl reads it: strings single-quoted, so that an id such as '907258334e52' or a
    path such as 'true' stays a string instead of turning into a number or a boolean."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, str):
        return "'" + value.replace("'", "''") + "'"
    return str(value)


def ros_arguments(parameters: Mapping[str, Any], remaps: Mapping[str, str] | None = None) -> list[str]:
    """`--ros-args -p name:=value ... -r from:=to ...`, every value in YAML form (strings quoted, lists in brackets)."""
    args = ['--ros-args']
    for name, value in parameters.items():
        text = ('[' + ', '.join(_yaml_scalar(v) for v in value) + ']' if isinstance(value, (list, tuple))
                else _yaml_scalar(value))
        args += ['-p', f'{name}:={text}']
    for source, target in (remaps or {}).items():
        args += ['-r', f'{source}:={target}']
    return args


def _die_with_parent() -> None:
    """In the child before exec: get SIGKILL when the parent thread dies, and its own session."""
    os.setsid()
    if sys.platform.startswith('linux'):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)


@dataclass
class Child:
    """One started process: its name, process and log file (None when it writes to this terminal)."""

    name: str
    process: subprocess.Popen[bytes]
    log: Path | None
    args: tuple[str, ...]

    def output(self) -> str:
        """Everything the child has written to its log so far."""
        if self.log is None or not self.log.exists():
            return ''
        return self.log.read_text(errors='replace')

    def tail(self, characters: int = 3000) -> str:
        """The end of the child's log."""
        return self.output()[-characters:]


class ProcessGroup:
    """Children in their own sessions, tied to this process's life; `stop_all` ends them newest first."""

    def __init__(self, log_dir: Path, env: Mapping[str, str] | None = None) -> None:
        self.log_dir = log_dir
        self.env = dict(os.environ if env is None else env)
        self.children: list[Child] = []
        self.restarts: list[tuple[str, int]] = []
        self._logs: set[Path] = set()

    def start(self, args: Sequence[str], *, name: str | None = None, terminal: bool = False,
              stdin: Any = None, env: Mapping[str, str] | None = None) -> Child:
        """Start `args` with output in `<name>.log` (or, with `terminal`, on this terminal's stdin/stdout)."""
        label = name or Path(args[0]).name
        log: Path | None = None
        out: IO[bytes] | None = None
        if not terminal:
            log = self.log_dir / f'{label}.log'
            number = 1
            while log in self._logs:
                log, number = self.log_dir / f'{label}-{number}.log', number + 1
            self._logs.add(log)
            out = log.open('wb')
        try:
            process = subprocess.Popen(list(args), stdin=stdin if stdin is not None or terminal else subprocess.DEVNULL,
                                       stdout=out, stderr=subprocess.STDOUT if out is not None else None,
                                       env=dict(env) if env is not None else self.env,
                                       preexec_fn=_die_with_parent)  # noqa: PLW1509 (setsid + prctl only)
        finally:
            if out is not None:
                out.close()
        child = Child(label, process, log, tuple(args))
        self.children.append(child)
        return child

    def start_node(self, package: str, executable: str, parameters: Mapping[str, Any], *,
                   remaps: Mapping[str, str] | None = None, name: str | None = None, terminal: bool = False,
                   extra: Sequence[str] = ()) -> Child:
        """Start a package's executable as `ros2 run` would, with parameters and remaps; LookupError if unknown."""
        path = find_executable(package, executable)
        return self.start([str(path), *ros_arguments(parameters, remaps), *extra], name=name or executable,
                          terminal=terminal)

    def restart(self, child: Child) -> Child:
        """Start an ended child again with the same arguments (its log goes on in `<name>-<n>.log`); the new Child.

        The new child takes the old one's place in `children`; `restarts` records (name, old exit status).
        """
        if child.process.poll() is None:
            raise RuntimeError(f'{child.name} (pid {child.process.pid}) still runs: only an ended child is restarted')
        index = self.children.index(child)
        self.restarts.append((child.name, child.process.returncode))
        self.children.pop(index)
        try:
            new = ProcessGroup.start(self, child.args, name=child.name, terminal=child.log is None)
        except BaseException:
            self.children.insert(index, child)
            raise
        self.children.remove(new)
        self.children.insert(index, new)
        return new

    def exited(self) -> list[Child]:
        """Children that have ended."""
        return [child for child in self.children if child.process.poll() is not None]

    def stop(self, child: Child, timeout: float = 10.0) -> int:
        """SIGINT to the child's session, SIGKILL after `timeout`; its exit status (a Ctrl-C is raised after it)."""
        with held():
            _signal(child.process, signal.SIGINT)
            try:
                child.process.wait(timeout)
            except subprocess.TimeoutExpired:
                _signal(child.process, signal.SIGKILL)
                child.process.wait()
        return child.process.returncode

    def kill(self, child: Child) -> None:
        """SIGKILL the child's session now (fault tests) and reap it."""
        _signal(child.process, signal.SIGKILL)
        child.process.wait()

    def stop_all(self, timeout: float = 10.0) -> dict[str, int]:
        """SIGINT to every running child (newest first), SIGKILL to those still running after `timeout`.

        A Ctrl-C pressed again meanwhile is raised after it (jointdep_node.interrupts): the stop is bounded.
        """
        with held():
            for child in reversed(self.children):
                _signal(child.process, signal.SIGINT)
            deadline = time.monotonic() + timeout
            for child in reversed(self.children):
                try:
                    child.process.wait(max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    _signal(child.process, signal.SIGKILL)
                    child.process.wait()
        return {child.name: child.process.returncode for child in self.children}


def _signal(process: subprocess.Popen[bytes], signum: int) -> None:
    """Signal the process's session, if it still runs."""
    if process.poll() is not None:
        return
    try:
        os.killpg(process.pid, signum)
    except ProcessLookupError:
        pass
