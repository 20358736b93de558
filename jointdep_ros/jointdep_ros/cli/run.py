"""`jointdep run PKG EXECUTABLE [ARGS...]`: start a package's executable as `ros2 run` does."""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys

from jointdep_node.processes import find_executable


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the package, the executable and the arguments passed through unchanged."""
    parser.add_argument('package', help='package name, looked up in the ament index')
    parser.add_argument('executable', help='executable in <prefix>/lib/<package>/')
    parser.add_argument('argv', nargs=argparse.REMAINDER, help='arguments for the executable, --ros-args included')


def main(args: argparse.Namespace) -> int:
    """Run the executable in the foreground, forward SIGINT/SIGTERM, return its exit code.

    The child stays in this process group, so that it can read this terminal (the human oracle) and
    a terminal's Ctrl-C reaches it directly as well as forwarded: nodes (jointdep_node.spinning) stop
    once however many stop signals they get.
    """
    try:
        path = find_executable(args.package, args.executable)
    except LookupError as exc:
        print(f'jointdep run: {exc}', file=sys.stderr)
        return 1
    started: list[subprocess.Popen[bytes]] = []

    def forward(signum: int, _frame: object) -> None:
        for child in started:
            child.send_signal(signum)

    previous = {sig: signal.signal(sig, forward) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        started.append(subprocess.Popen([str(path), *args.argv]))
        code = started[0].wait()
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return code if code >= 0 else 128 - code
