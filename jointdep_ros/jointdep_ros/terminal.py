"""Questions for the person at a node's terminal: a reader thread, explicit answers only, EOF and interrupt."""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable
from typing import TextIO, TypeVar

__all__ = ['Terminal', 'parse_locking_answer']

T = TypeVar('T')

_LOCKED = {'locked': True, 'l': True, 'unlocked': False, 'u': False}


def parse_locking_answer(line: str) -> bool | None:
    """True for locked/l, False for unlocked/u (any case, surrounding blanks ignored), None otherwise."""
    return _LOCKED.get(line.strip().lower())


class Terminal:
    """Asks one question at a time on `sink` and reads the answer lines from `source`.

    Lines typed while no question is pending are ignored (counted), so a stale line never answers a
    later question. `ask` returns None when the source has ended (EOF) or `interrupt` was called.
    """

    def __init__(self, source: TextIO, sink: TextIO) -> None:
        self._source = source
        self._sink = sink
        self._lines: queue.Queue[str | None] = queue.Queue()
        self._asking = threading.Event()
        self._interrupted = threading.Event()
        self._ended = threading.Event()
        self._one_question = threading.Lock()
        self.ignored_lines = 0
        threading.Thread(target=self._read, name='terminal-reader', daemon=True).start()

    @property
    def ended(self) -> bool:
        """Whether the source has reached end of file."""
        return self._ended.is_set()

    def _read(self) -> None:
        try:
            for line in iter(self._source.readline, ''):
                if self._asking.is_set():
                    self._lines.put(line)
                else:
                    self.ignored_lines += 1
        except (OSError, ValueError):
            pass  # the source was closed under us: same as end of file
        self._ended.set()
        self._lines.put(None)

    def say(self, text: str) -> None:
        """Write a line to the person."""
        self._sink.write(text + '\n')
        self._sink.flush()

    def ask(self, question: str, parse: Callable[[str], T | None], again: str) -> T | None:
        """Print `question`, read lines until `parse` accepts one (printing `again` otherwise).

        Returns the parsed answer, or None on end of file or interrupt.
        """
        with self._one_question:
            if self._ended.is_set():
                return None
            self._interrupted.clear()
            self._asking.set()
            self.say(question)
            try:
                while True:
                    try:
                        line = self._lines.get(timeout=0.05)
                    except queue.Empty:
                        if self._interrupted.is_set() or self._ended.is_set() and self._lines.empty():
                            return None
                        continue
                    if line is None:
                        return None
                    answer = parse(line)
                    if answer is not None:
                        return answer
                    self.say(again)
            finally:
                self._asking.clear()

    def interrupt(self) -> None:
        """Make a pending `ask` return None (Ctrl-C at the terminal)."""
        self._interrupted.set()
