"""Every console script is where `ros2 run` looks for it, and `jointdep run` starts it."""

from __future__ import annotations

import re
import signal
import subprocess
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix

from support import wait_until

REPO = Path(__file__).resolve().parents[2]
PACKAGES = ('jointdep_core', 'jointdep_sim', 'jointdep_ros')
# Executables that are command-line tools rather than nodes: checked through --help.
TOOLS = {'jointdep'}


def console_scripts() -> list[tuple[str, str]]:
    """(package, executable) for every console_scripts entry declared in the packages' setup.py."""
    found = []
    for package in PACKAGES:
        text = (REPO / package / 'setup.py').read_text()
        block = re.search(r"'console_scripts':\s*\[(.*?)\]", text, re.S)
        if block:
            found += [(package, name) for name in re.findall(r"'([\w-]+)\s*=", block.group(1))]
    return found


def test_the_jointdep_command_is_declared() -> None:
    assert ('jointdep_ros', 'jointdep') in console_scripts()


@pytest.mark.parametrize(('package', 'executable'), console_scripts())
def test_executable_is_installed_where_ros2_run_looks(package: str, executable: str) -> None:
    path = Path(get_package_prefix(package)) / 'lib' / package / executable
    assert path.is_file(), path
    assert path.stat().st_mode & 0o111, f'{path} is not executable'


@pytest.mark.parametrize(('package', 'executable'), console_scripts())
def test_jointdep_run_starts_the_executable(package: str, executable: str, processes, ros_probe) -> None:
    if executable in TOOLS:
        done = subprocess.run(['jointdep', 'run', package, executable, '--help'], capture_output=True,
                              text=True, timeout=60, env=processes.env)
        assert done.returncode == 0, done.stderr
        assert 'usage' in done.stdout.lower()
        return
    proc = processes.start(['jointdep', 'run', package, executable], name=executable)
    seen = lambda: any(executable in name for name in ros_probe.node.get_node_names())  # noqa: E731
    assert ros_probe.spin_until(seen, 30.0), processes.output(proc)
    proc.send_signal(signal.SIGINT)  # to `jointdep run` only: it must forward the signal
    assert wait_until(lambda: proc.poll() is not None, 15.0), 'SIGINT was not forwarded'
    assert proc.returncode == 0, processes.output(proc)


def test_jointdep_run_passes_arguments_and_returns_the_exit_code(ros_env) -> None:
    done = subprocess.run(['jointdep', 'run', 'jointdep_ros', 'jointdep', 'no-such-verb'],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert "unknown verb 'no-such-verb'" in done.stderr


def test_jointdep_run_unknown_package_lists_packages(ros_env) -> None:
    done = subprocess.run(['jointdep', 'run', 'no_such_pkg', 'x'], capture_output=True, text=True, timeout=60)
    assert done.returncode == 1
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "package 'no_such_pkg' not found" in lines[0] and 'jointdep_ros' in lines[0]


def test_jointdep_run_unknown_executable_lists_executables(ros_env) -> None:
    done = subprocess.run(['jointdep', 'run', 'jointdep_ros', 'nope'], capture_output=True, text=True, timeout=60)
    assert done.returncode == 1
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "no executable 'nope'" in lines[0] and 'jointdep' in lines[0].split('executables:')[1]


def test_jointdep_help_lists_the_verbs() -> None:
    done = subprocess.run(['jointdep', '--help'], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0
    assert re.search(r'^\s+run\s', done.stdout, re.M)
