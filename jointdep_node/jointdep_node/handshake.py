"""Making sure a server's responses reach this client before a request that acts is sent.

A Fast DDS server drops its response to a client whose response reader it has not matched yet
("failed to send response ... (timeout): client will not receive response", ros2/rmw_fastrtps#706;
the discovery race behind it: the server's response writer has not discovered the client's response
reader when the request arrives, ros2/ros2#1253), which the client's `server_is_ready` /
`service_is_ready` cannot see: a fresh client's first request can be carried out with its answer lost.
Every client of a server that acts shakes hands here, the one place that knows the workaround. A request that
acts (a goal that moves the furniture, a question a person or a probing push answers) must not be
sent twice, so one the server refuses without acting on it is sent, again every `resend` seconds,
until one is answered; from then on the server's responses reach this client. A MoveJoints server
rejects the refused goal at the goal response (jointdep_node.moves): that response is the answer.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from rclpy.task import Future

from jointdep_msgs.action import MoveJoints
from jointdep_msgs.srv import QueryLockingState

__all__ = ['RESEND_PERIOD', 'Handshake', 'is_refused_goal', 'is_refused_query', 'refused_goal', 'refused_query']

RESEND_PERIOD = 2.0      # [s] a refused request unanswered this long is sent again


class Handshake:
    """Refused requests sent to one server until one is answered; poll `answered()` from any thread."""

    def __init__(self, send: Callable[[], Future], ready: Callable[[], bool], resend: float = RESEND_PERIOD) -> None:
        """`send()` sends one refused request (its future); `ready()` says whether the server is seen."""
        self._send, self._ready, self._resend = send, ready, resend
        self._sent: list[Future] = []
        self._last = -float('inf')
        self._lock = threading.Lock()

    @classmethod
    def for_goals(cls, client: Any) -> Handshake:
        """For a MoveJoints action client: sends refused_goal()."""
        return cls(lambda: client.send_goal_async(refused_goal()), client.server_is_ready)

    @classmethod
    def for_requests(cls, client: Any) -> Handshake:
        """For a QueryLockingState service client: sends refused_query()."""
        return cls(lambda: client.call_async(refused_query()), client.service_is_ready)

    def answered(self) -> bool:
        """Whether a refused request has been answered; if not, send one (again) once the server is seen."""
        with self._lock:
            if any(future.done() for future in self._sent):
                return True
            now = time.monotonic()
            if now - self._last >= self._resend and self._ready():
                self._sent.append(self._send())
                self._last = now
            return False

    @property
    def sent(self) -> int:
        """How many refused requests have been sent."""
        return len(self._sent)


def refused_goal() -> MoveJoints.Goal:
    """A MoveJoints goal naming no joint: every server rejects it (REJECTED_INVALID) without moving anything."""
    return MoveJoints.Goal()


def refused_query() -> QueryLockingState.Request:
    """A QueryLockingState request naming no joint: answered `success: false` without asking anybody."""
    return QueryLockingState.Request(joint='')


def is_refused_goal(goal: Any) -> bool:
    """Whether a MoveJoints goal names no joint and no position: a client's handshake, whose refusal is
    logged as information, not as a warning (every client sends one before its first goal)."""
    return not goal.names and not goal.positions


def is_refused_query(joint: str) -> bool:
    """Whether a QueryLockingState request names no joint: a client's handshake (as is_refused_goal)."""
    return joint == ''
