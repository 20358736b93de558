"""Ctrl-C in a `jointdep` command: a KeyboardInterrupt raised between two rclpy calls, never inside one.

Python runs a signal's handler in the main thread at its next bytecode, and rclpy runs bytecode inside
its C++ calls: taking a message builds the Python message (its constructor and setters). A
KeyboardInterrupt raised there leaves the C++ side a null message, and pybind11 turns that into a
RuntimeError with a traceback ("Unable to convert call argument '0' to Python object") instead of the
interrupt. So the command's SIGINT handler (`install`) only notes a Ctrl-C that arrives while the main
thread is inside `held()`, and `held()` raises it as its block ends.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ['held', 'install']


class _Interrupts:
    """How deep the main thread is in held blocks, and whether a Ctrl-C waits for the outermost to end."""

    def __init__(self) -> None:
        self.depth = 0
        self.pending = False

    def on_signal(self, _signum: int, _frame: object) -> None:
        """SIGINT, run by Python in the main thread: KeyboardInterrupt now, or noted while held."""
        if self.depth:
            self.pending = True
            return
        raise KeyboardInterrupt


_STATE = _Interrupts()


def install() -> None:
    """Make SIGINT a KeyboardInterrupt that `held()` blocks keep out (a command's main thread, before it starts)."""
    _STATE.pending = False
    signal.signal(signal.SIGINT, _STATE.on_signal)


@contextmanager
def held() -> Iterator[None]:
    """Keep Ctrl-C out of the block (rclpy calls, an orderly stop); raise its KeyboardInterrupt when the block ends.

    Only the main thread runs signal handlers, so in any other thread this holds nothing back. Without
    `install` (a test process, a node with its own handler) a Ctrl-C is not held either.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _STATE.depth += 1
    try:
        yield
    finally:
        _STATE.depth -= 1
        if not _STATE.depth and _STATE.pending:
            _STATE.pending = False
            raise KeyboardInterrupt
