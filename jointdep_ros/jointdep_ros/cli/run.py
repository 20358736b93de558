"""`jointdep run PKG EXECUTABLE [ARGS...]`: start a package's executable as `ros2 run` does."""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
from pathlib import Path

from ament_index_python.packages import PackageNotFoundError, get_package_prefix, get_packages_with_prefixes


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the package, the executable and the arguments passed through unchanged."""
    parser.add_argument('package', help='package name, looked up in the ament index')
    parser.add_argument('executable', help='executable in <prefix>/lib/<package>/')
    parser.add_argument('argv', nargs=argparse.REMAINDER, help='arguments for the executable, --ros-args included')


def executables(package: str) -> list[str]:
    """Names of the executables a package installs to `<prefix>/lib/<package>/`."""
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


def main(args: argparse.Namespace) -> int:
    """Run the executable in the foreground, forward SIGINT/SIGTERM, return its exit code."""
    try:
        path = find_executable(args.package, args.executable)
    except LookupError as exc:
        print(f'jointdep run: {exc}', file=sys.stderr)
        return 1
    child = subprocess.Popen([str(path), *args.argv])

    def forward(signum: int, _frame: object) -> None:
        child.send_signal(signum)

    previous = {sig: signal.signal(sig, forward) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        while True:
            try:
                code = child.wait()
                break
            except KeyboardInterrupt:
                continue
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return code if code >= 0 else 128 - code
