"""Waits that a coroutine callback awaits, so that one single-threaded executor serves a node.

A callback that must wait (a motion's end, the arm at rest, a late input) awaits `Waits.until(ready,
timeout)` instead of blocking its thread: an rclpy Future that ends True once `ready()` holds and
False once `timeout` wall seconds have passed. The predicates read the node's state, which every
callback changes in the same thread: no lock. The node calls `check()` where that state changes (a
subscription, a timer); a wall-clock timer checks every `period` too, for deadlines and for state no
callback announces (a goal's cancel request).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.task import Future

__all__ = ['CHECK_PERIOD', 'Waits']

CHECK_PERIOD = 0.02      # [s] of wall time between two checks when no callback asks for one


class Waits:
    """The pending waits of one node's coroutine callbacks."""

    def __init__(self, node: Node, period: float = CHECK_PERIOD) -> None:
        self._pending: list[tuple[Callable[[], bool], float, Future]] = []
        node.create_timer(period, self.check, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def until(self, ready: Callable[[], bool], timeout: float = math.inf) -> Future:
        """A future ending True once `ready()` holds (now, or at a later `check`), False after `timeout` [s]."""
        future = Future()
        if ready():
            future.set_result(True)
        else:
            self._pending.append((ready, time.monotonic() + timeout, future))
        return future

    def check(self) -> None:
        """End the waits whose condition holds or whose deadline has passed."""
        now = time.monotonic()
        pending, self._pending = self._pending, []
        for ready, deadline, future in pending:
            if ready():
                future.set_result(True)
            elif now >= deadline:
                future.set_result(False)
            else:
                self._pending.append((ready, deadline, future))
