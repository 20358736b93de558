"""Making sure an action server's goal responses reach this client before a goal that acts is sent.

A Fast DDS server drops its response to a client whose response reader it has not matched yet
("failed to send response (timeout)"), which the client's `server_is_ready` cannot see: a fresh
client's first goal can be carried out with its response lost. A goal that moves something must not
be sent twice, so a goal the server turns down without acting on it is sent, again every `resend`
seconds, until one is answered; from then on the server's goal responses reach this client.
"""

from __future__ import annotations

import threading
import time
from typing import Any

from rclpy.task import Future

__all__ = ['RESEND_PERIOD', 'GoalHandshake', 'is_handshake']

RESEND_PERIOD = 2.0      # [s] a refused goal unanswered this long is sent again


class GoalHandshake:
    """Refused goals sent to one action server until one is answered; poll `answered()` from any thread."""

    def __init__(self, client: Any, refused: Any, resend: float = RESEND_PERIOD) -> None:
        """`refused`: a goal the server turns down without acting (for MoveJoints, one that names no joint)."""
        self._client, self._refused, self._resend = client, refused, resend
        self._sent: list[Future] = []
        self._last = -float('inf')
        self._lock = threading.Lock()

    def answered(self) -> bool:
        """Whether a refused goal has been answered; if not, send one (again) once the server is seen."""
        with self._lock:
            if any(future.done() for future in self._sent):
                return True
            now = time.monotonic()
            if now - self._last >= self._resend and self._client.server_is_ready():
                self._sent.append(self._client.send_goal_async(self._refused))
                self._last = now
            return False

    @property
    def sent(self) -> int:
        """How many refused goals have been sent."""
        return len(self._sent)


def is_handshake(goal: Any) -> bool:
    """Whether a MoveJoints goal names no joint and no position: a client's GoalHandshake, whose refusal is
    logged as information, not as a warning (every client sends one before its first goal)."""
    return not goal.names and not goal.positions
