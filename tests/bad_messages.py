"""Bad messages every node must refuse, and a watch on a node's log to publish them until it says so.

Shared by the bad-input tests of every node (tests/ros/test_bad_input.py, test_bad_input_pr2.py): each
entry is (label, message, the text of the node's warning after `<topic>: rejected: `).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from typing import Any

from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState

from waits import publish_until

__all__ = ['BAD_JOINT_STATES', 'BAD_WRENCHES', 'HUGE', 'INF', 'NAN', 'TIMEOUT', 'LogWatch', 'set_stamp', 'state_msg',
           'wrench_msg']

HUGE = 100_000                 # entries of an oversized message: far beyond any bound, a few MB on the wire
TIMEOUT = 30.0
NAN, INF = math.nan, math.inf


def set_stamp(msg: Any, t: float) -> Any:
    """`msg` with its header stamped `t` [s]."""
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int(round((t - int(t)) * 1e9))
    return msg


class LogWatch:
    """A node's output from a mark on: publish until a line appears there, so every wait is for a log line."""

    def __init__(self, processes: Any, proc: Any, probe: Any) -> None:
        self.processes, self.proc, self.probe = processes, proc, probe

    def text(self, after: int = 0) -> str:
        return self.processes.output(self.proc)[after:]

    def mark(self) -> int:
        return len(self.processes.output(self.proc))

    def publish_until(self, publish: Callable[[], None], pattern: str) -> str:
        """Publish until `pattern` (a regex) appears after this call began; the matching line."""
        after = self.mark()
        publish_until(self.probe, publish, lambda: re.search(pattern, self.text(after)), TIMEOUT)
        assert self.proc.poll() is None, self.text()[-3000:]
        match = re.search(pattern, self.text(after))
        assert match is not None
        return match.group(0)

    def wait(self, pattern: str, after: int = 0) -> re.Match[str]:
        assert self.probe.spin_until(lambda: re.search(pattern, self.text(after)), TIMEOUT), \
            f'no {pattern!r} in:\n{self.text(after)[-3000:]}'
        match = re.search(pattern, self.text(after))
        assert match is not None
        return match


def state_msg(names: list[str], positions: list[float], velocity: list[float] | None = None,
              effort: list[float] | None = None, t: float = 0.0) -> JointState:
    """A JointState stamped `t` [s]."""
    return set_stamp(JointState(name=names, position=positions, velocity=velocity or [], effort=effort or []), t)


# Bad joint states: every one names the key with a good position, so a node that took any part of one would
# know the key. (label, message, the warning's text after `<topic>: rejected: `).
BAD_JOINT_STATES: list[tuple[str, JointState, str]] = [
    ('nan position', state_msg(['drawer', 'key'], [NAN, 1.0]), 'position[0] (drawer) is nan, not a finite number'),
    ('inf position', state_msg(['drawer', 'key'], [-INF, 1.0]), 'position[0] (drawer) is -inf, not a finite number'),
    ('overflowing position', state_msg(['drawer', 'key'], [1e308, 1.0]),
     'position[0] (drawer) is 1e+308, beyond +-1000'),
    ('inf velocity', state_msg(['drawer', 'key'], [0.0, 1.0], [INF, 0.0]), 'velocity[0] (drawer) is inf'),
    ('overflowing effort', state_msg(['drawer', 'key'], [0.0, 1.0], effort=[1e308, 0.0]),
     'effort[0] (drawer) is 1e+308, beyond +-1e+06'),
    ('fewer positions', state_msg(['drawer', 'key'], [1.0]), '2 names but 1 positions'),
    ('more velocities', state_msg(['drawer', 'key'], [0.0, 1.0], [0.0, 0.0, 0.0]), '2 names but 3 velocity values'),
    ('duplicated name', state_msg(['key', 'key'], [1.0, 1.0]), "name[1] 'key' appears twice"),
    ('empty name', state_msg(['key', ''], [1.0, 0.0]), "name[1] '' is not a joint name"),
    ('malformed name', state_msg(['key', ' drawer'], [1.0, 0.0]), "name[1] ' drawer' is not a joint name"),
    ('only unknown names', state_msg(['door', 'lid'], [1.0, 0.0]),
     "name 'door' is not a joint of this world (and no known joint is named)"),
    ('empty message', state_msg([], []), 'name is empty: a joint state names no joint'),
    ('oversized message', state_msg(['key'] + [f'j{k}' for k in range(HUGE - 1)], [1.0] * HUGE),
     f'{HUGE} entries in name/position/velocity/effort, more than 1000'),
    ('outside the limits', state_msg(['drawer', 'key'], [5.0, 1.0]),
     'position[0] (drawer) is 5, outside its limits [0, 0.35] by more than 0.05'),
    ('negative stamp', state_msg(['drawer', 'key'], [0.0, 1.0], t=-1.0), 'header.stamp sec=-1 nanosec=0 is not a time'),
]


def wrench_msg(t: float, force: tuple[float, float, float] = (0.0, 0.0, 0.0),
               torque: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> WrenchStamped:
    """A WrenchStamped stamped `t` [s]: force [N] and torque [N m]."""
    msg = set_stamp(WrenchStamped(), t)
    msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = force
    msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z = torque
    return msg


BAD_WRENCHES: list[tuple[str, WrenchStamped, str]] = [
    ('nan force', wrench_msg(0.0, (NAN, 0.0, 0.0)), 'wrench.force.x is nan, not a finite number'),
    ('inf torque', wrench_msg(0.0, torque=(0.0, 0.0, INF)), 'wrench.torque.z is inf, not a finite number'),
    ('overflowing force', wrench_msg(0.0, (0.0, 1e308, 0.0)), 'wrench.force.y is 1e+308, beyond +-1e+06'),
    ('overflowing torque', wrench_msg(0.0, torque=(-1e308, 0.0, 0.0)), 'wrench.torque.x is -1e+308, beyond +-1e+06'),
]
