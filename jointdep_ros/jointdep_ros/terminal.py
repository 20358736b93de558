"""Questions for the person at a node's terminal: a reader thread, explicit answers only, EOF and interrupt.

A question is awaited (jointdep_node.waits), so the node's one executor thread serves its other
callbacks while the person thinks.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable
from typing import TextIO, TypeVar

from rclpy.node import Node

from jointdep_node.spinning import stop_soon
from jointdep_node.waits import Waits

__all__ = ['END_OF_INPUT', 'Terminal', 'parse_locking_answer', 'stop_at_end_of_input']

T = TypeVar('T')

# Why a question got no answer once the input has ended (a pipe drained, Ctrl-D at a terminal).
END_OF_INPUT = 'the input ended (EOF)'

_LOCKED = {'locked': True, 'l': True, 'unlocked': False, 'u': False}


def parse_locking_answer(line: str) -> bool | None:
    """True for locked/l, False for unlocked/u (any case, surrounding blanks ignored), None otherwise."""
    return _LOCKED.get(line.strip().lower())


class Terminal:
    """Asks one question at a time on `sink` and reads the answer lines from `source`.

    From a pipe or a file every line is an answer, in order, typed ahead or not (a script of answers:
    `printf 'l\\nu\\n' | ...`). At a terminal, lines typed while no question is pending are dropped
    (counted), so a stray Enter never confirms a question not yet shown. `ask` returns None once the
    source has ended and its lines are used up (`ended`), or when `interrupt` was called. Its callers
    ask one question at a time (one goal, or a service in a mutually exclusive callback group).
    """

    def __init__(self, source: TextIO, sink: TextIO, waits: Waits) -> None:
        self._source = source
        self._sink = sink
        self._waits = waits
        self._typed_ahead = not _is_terminal(source)
        self._lines: queue.Queue[str] = queue.Queue()
        self._asking = threading.Event()
        self._interrupted = False
        self._source_ended = threading.Event()
        self._end_said = False
        self.ignored_lines = 0
        threading.Thread(target=self._read, name='terminal-reader', daemon=True).start()

    @property
    def ended(self) -> bool:
        """Whether the source has ended and every line it gave has been used: no question can be answered now."""
        return self._source_ended.is_set() and self._lines.empty()

    def say_end_once(self) -> bool:
        """True the first time it is asked after the input ended (whoever asks then says so), False after."""
        if not self.ended or self._end_said:
            return False
        self._end_said = True
        return True

    def _read(self) -> None:
        try:
            for line in iter(self._source.readline, ''):
                if self._typed_ahead or self._asking.is_set():
                    self._lines.put(line)
                else:
                    self.ignored_lines += 1
        except (OSError, ValueError):
            pass  # the source was closed under us: same as end of file
        self._source_ended.set()

    def say(self, text: str) -> None:
        """Write a line to the person."""
        self._sink.write(text + '\n')
        self._sink.flush()

    async def ask(self, question: str, parse: Callable[[str], T | None], again: str) -> T | None:
        """Print `question`, read lines until `parse` accepts one (printing `again` otherwise).

        Returns the parsed answer, or None once the source has ended or on interrupt.
        """
        if self.ended:
            return None
        self._interrupted = False
        self._asking.set()
        self.say(question)
        try:
            while True:
                await self._waits.until(lambda: not self._lines.empty() or self._interrupted or self.ended)
                try:
                    line = self._lines.get_nowait()
                except queue.Empty:
                    return None        # interrupted, or the input ended
                answer = parse(line)
                if answer is not None:
                    return answer
                self.say(again)
        finally:
            self._asking.clear()

    def interrupt(self) -> None:
        """Make a pending `ask` return None (Ctrl-C at the terminal)."""
        self._interrupted = True


def stop_at_end_of_input(node: Node, terminal: Terminal, what: str) -> None:
    """When `terminal`'s input has ended: say once that no more `what` (e.g. 'questions can be answered'), and stop.

    The node ends with exit status 1 soon after the caller has returned its answer (a failure): nobody
    is left to answer, and a node that stayed would fail every later request without saying why a
    person did not answer.
    """
    if terminal.say_end_once():
        node.get_logger().error(f'{END_OF_INPUT}: no more {what}; stopping (exit status 1)')
        stop_soon(node, 1, END_OF_INPUT)


def _is_terminal(source: TextIO) -> bool:
    """Whether `source` is an interactive terminal (a closed or odd stream counts as not one)."""
    try:
        return source.isatty()
    except (OSError, ValueError):
        return False
