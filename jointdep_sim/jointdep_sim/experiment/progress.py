"""A progress bar for long batch runs: redrawn in place on a terminal, a line every few percent otherwise."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TextIO

__all__ = ['Progress']


class Progress:
    """Counts finished episodes out of `total` and shows elapsed time and an estimate of what is left."""

    def __init__(self, total: int, *, stream: TextIO | None, width: int = 30) -> None:
        """Start the clock; `stream` None draws nothing."""
        self.total = total
        self.done = 0
        self.stream = stream
        self.width = width
        self.started = time.monotonic()
        self.interactive = bool(stream is not None and stream.isatty())
        self._last_percent = -100
        self.detail: Callable[[], str] | None = None    # more to show after the times, e.g. the working nodes
        self.draw()

    def advance(self, count: int = 1) -> None:
        """Record `count` more finished episodes and redraw."""
        self.done += count
        self.draw()

    def draw(self) -> None:
        """Write the bar: in place on a terminal, else only when 5 % more are done."""
        if self.stream is None:
            return
        fraction = self.done / self.total if self.total else 1.0
        percent = int(100 * fraction)
        if not self.interactive and percent - self._last_percent < 5 and self.done < self.total:
            return
        self._last_percent = percent
        elapsed = time.monotonic() - self.started
        left = elapsed / self.done * (self.total - self.done) if self.done else float('nan')
        filled = int(round(self.width * fraction))
        bar = '#' * filled + '.' * (self.width - filled)
        text = (f'[{bar}] {self.done}/{self.total} episodes {percent:3d}% '
                f'elapsed {_clock(elapsed)} left {_clock(left)}')
        if self.detail is not None:
            text += f' {self.detail()}'
        self.stream.write(('\r' + text) if self.interactive else text + '\n')
        self.stream.flush()

    def close(self) -> None:
        """End the in-place line."""
        if self.stream is not None and self.interactive:
            self.stream.write('\n')
            self.stream.flush()


def _clock(seconds: float) -> str:
    """`h:mm:ss`, or `?` while unknown."""
    if seconds != seconds:
        return '?'
    whole = int(round(seconds))
    return f'{whole // 3600}:{whole // 60 % 60:02d}:{whole % 60:02d}'
