"""Whether the arm is at rest after the last command, judged only on robot states that came after it.

A node that falls behind its robot's joint-state stream (a busy machine: a Python reader seconds
behind a 100 Hz stream) still has states in its queue that the robot published before the node's
last command. Judged on those, an arm that a cancelled motion had already turned looks at rest where
it started, and the next motion is planned from there: the controller leaves its path at once (a key
turn aborted 0.11 rad off, ending BLOCKED as if a lock held it). So a state counts for rest, and for
the robot time passed since a command, only when this host received it after the command was sent:
both times are this host's clock (the DDS reception time against the time of publishing), so no clock
is shared with the robot. States that spend long on the way (a link that queues them) are not
caught: rest then needs `rest_time` longer than that delay.
"""

from __future__ import annotations

from collections.abc import Mapping

__all__ = ['ArmRest']


class ArmRest:
    """Rest of the arm's joints (each within `still` [rad] of where rest began) in robot states received after
    the last command.

    Times: `stamp` is the robot's (joint-state header, seconds); `received_ns` and `sent_ns` are this host's
    clock in nanoseconds, the same clock for both.
    """

    def __init__(self, still: float) -> None:
        self.still = still
        self._sent_ns = 0
        self._first: float | None = None        # stamp of the first state received after the last command
        self._latest = 0.0                       # stamp of the latest state received after it
        self._rest: tuple[float, dict[str, float]] | None = None    # since when, and where, the arm is still

    def commanded(self, sent_ns: int) -> None:
        """A command was sent at `sent_ns`: rest and robot time are measured again from the next state after it."""
        self._sent_ns = sent_ns
        self._first = None
        self._rest = None

    def restart(self) -> None:
        """The robot's clock jumped: robot time across the jump means nothing; measure again from the next state."""
        self._first = None
        self._rest = None

    def observe(self, stamp: float, received_ns: int, arm: Mapping[str, float]) -> bool:
        """Take a robot state of the arm; whether it came after the last command (and so counts)."""
        if received_ns < self._sent_ns:
            return False
        if self._first is None:
            self._first = stamp
        self._latest = stamp
        if self._rest is None or any(abs(value - self._rest[1].get(name, value)) > self.still
                                     for name, value in arm.items()):
            self._rest = (stamp, dict(arm))
        return True

    @property
    def since_command(self) -> float:
        """Robot time [s] the states received after the last command span (0 before the first of them)."""
        return 0.0 if self._first is None else self._latest - self._first

    def resting(self, rest_time: float) -> bool:
        """Whether the arm has been still for `rest_time` [s] of robot time, all after the last command."""
        return self._rest is not None and self._latest - self._rest[0] >= rest_time
