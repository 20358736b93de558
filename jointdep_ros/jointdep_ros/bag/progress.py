"""Progress of a playback: a line at every tenth of the bag's time span, so a long play is not silent."""

from __future__ import annotations

from collections.abc import Callable

from .player import PlayedMessage

__all__ = ['PlayProgress']

_NS_PER_S = 1_000_000_000


class PlayProgress:
    """An `on_message` callback of BagPlayer.play that hands `emit` a line each time another tenth is played.

    The tenths are of bag time from `start_ns` to `end_ns`, so the lines fall where the bag's
    messages do, at any rate; the last tenth is left to the caller's closing line. A pass of
    `--loop` starts the count again.
    """

    def __init__(self, start_ns: int, end_ns: int, emit: Callable[[str], None], *, parts: int = 10) -> None:
        self._start, self._span = start_ns, max(0, end_ns - start_ns)
        self._emit, self._parts = emit, parts
        self._next = 1
        self._played = 0
        self._last = start_ns

    def __call__(self, message: PlayedMessage) -> None:
        """Count `message`; emit a line when it is the first beyond the next tenth."""
        if message.timestamp < self._last:      # a new pass of a looped play
            self._next, self._played = 1, 0
        self._last = message.timestamp
        self._played += 1
        if self._span == 0:
            return
        part = (message.timestamp - self._start) * self._parts // self._span
        if self._next <= part < self._parts:
            self._emit(f'played {self._played} messages: {part * 100 // self._parts} % of the bag '
                       f'({(message.timestamp - self._start) / _NS_PER_S:.1f} of {self._span / _NS_PER_S:.1f} s)')
            self._next = part + 1
