"""Ctrl-C in a `jointdep` command: a KeyboardInterrupt raised between two rclpy calls, never inside one.

Python runs a signal's handler in the main thread at its next bytecode, and rclpy runs bytecode inside
its C++ calls: taking a message builds the Python message (its constructor and setters). A
KeyboardInterrupt raised there leaves the C++ side a null message, and pybind11 turns that into a
RuntimeError with a traceback ("Unable to convert call argument '0' to Python object") instead of the
interrupt. So the command's SIGINT handler (`install`) only notes a Ctrl-C that arrives while the main
thread is inside `held()`, and `held()` raises it as its block ends. While a command's private node
lives (`deferred`, jointdep_node.context) a Ctrl-C waits for the end of the next held block, its next spin:
rclpy's own Python code (creating a subscription appends it to one list and its event handlers to another)
is never cut in two, wherever the command calls it.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ['deferred', 'held', 'install', 'undeferred']


class _Interrupts:
    """How deep the main thread is in held blocks, how many private nodes it keeps, and whether a Ctrl-C waits."""

    def __init__(self) -> None:
        self.depth = 0
        self.nodes = 0
        self.pending = False

    def on_signal(self, _signum: int, _frame: object) -> None:
        """SIGINT, run by Python in the main thread: KeyboardInterrupt now, or noted while held."""
        if self.depth or self.nodes:
            self.pending = True
            return
        raise KeyboardInterrupt


_STATE = _Interrupts()


def install() -> None:
    """Make SIGINT a KeyboardInterrupt that `held()` blocks keep out (a command's main thread, before it starts)."""
    _STATE.pending = False
    signal.signal(signal.SIGINT, _STATE.on_signal)


def deferred() -> bool:
    """A private node starts in the main thread: until `undeferred`, Ctrl-C is raised at held blocks' ends only.

    False (nothing to undo) in any other thread, whose code signal handlers never interrupt.
    """
    if threading.current_thread() is not threading.main_thread():
        return False
    _STATE.nodes += 1
    return True


def undeferred() -> None:
    """The private node that `deferred` announced has gone (its held close raises a waiting Ctrl-C)."""
    _STATE.nodes -= 1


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
