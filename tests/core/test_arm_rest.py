"""ArmRest: rest and robot time after a command count only robot states received after it was sent.

The stream is what a reader seconds behind its robot takes: states the robot published before the
reader's last command, received (this host's clock) before it was sent, then the states after it.
"""

from __future__ import annotations

from jointdep_core.kinematics.arm_rest import ArmRest

STILL = 1e-4            # rad
PERIOD = 0.01           # s between robot states (100 Hz)
SENT_NS = 5_000_000_000


def _feed(rest: ArmRest, start: float, count: int, received_ns: int, roll: float, speed: float = 0.0) -> bool:
    """`count` states from robot time `start`, the roll turning at `speed` [rad/s]; whether the last one counted."""
    counted = False
    for k in range(count):
        counted = rest.observe(start + k * PERIOD, received_ns + k, {'roll': roll + speed * k * PERIOD,
                                                                      'flex': 0.3})
    return counted


def test_states_received_before_the_command_never_show_rest_after_it() -> None:
    rest = ArmRest(STILL)
    _feed(rest, 10.0, 20, SENT_NS - 1_000_000_000, roll=-4.47)
    assert rest.resting(0.05)
    rest.commanded(SENT_NS)
    # a backlog of 100 states (1 s) of the arm still where the cancelled turn started, taken after the command
    assert not _feed(rest, 10.2, 100, SENT_NS - 500_000_000, roll=-4.47)
    assert not rest.resting(0.0) and rest.since_command == 0.0
    # then the states after it: the arm where the turn left it, still
    assert _feed(rest, 11.2, 3, SENT_NS + 1, roll=-4.36)
    assert rest.resting(0.015) and not rest.resting(0.05)
    assert abs(rest.since_command - 0.02) < 1e-9
    _feed(rest, 11.23, 4, SENT_NS + 10, roll=-4.36)
    assert rest.resting(0.05)


def test_an_arm_still_moving_after_the_command_is_not_at_rest_until_it_stops() -> None:
    rest = ArmRest(STILL)
    rest.commanded(SENT_NS)
    _feed(rest, 0.0, 20, SENT_NS, roll=-4.4, speed=1.5)
    assert not rest.resting(0.05)
    assert abs(rest.since_command - 0.19) < 1e-9
    _feed(rest, 0.2, 5, SENT_NS + 100, roll=-4.36)           # stopped: 0.04 s of stillness
    assert not rest.resting(0.05)
    _feed(rest, 0.25, 2, SENT_NS + 200, roll=-4.36 + 0.5 * STILL)
    assert rest.resting(0.05)


def test_a_clock_jump_measures_again_from_the_next_state() -> None:
    rest = ArmRest(STILL)
    _feed(rest, 50.0, 10, SENT_NS, roll=0.0)
    assert rest.resting(0.05)
    rest.restart()
    assert not rest.resting(0.05) and rest.since_command == 0.0
    _feed(rest, 0.0, 6, SENT_NS + 100, roll=0.0)
    assert rest.resting(0.05)
