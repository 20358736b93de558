"""Rejections, every node's one way to refuse input: counted per kind, warned about per topic and kind."""

from __future__ import annotations

import math

from jointdep_node.rejections import REJECTIONS_AT_EXIT, Rejection, RejectionKind, Rejections, read_exit_line


def _rejections(period: float) -> tuple[Rejections, list[str]]:
    """Rejections whose warnings are kept in a list, throttled by a fixed `period` [s]."""
    warnings: list[str] = []
    return Rejections(warnings.append, lambda: period), warnings


def test_rejections_are_counted_per_kind_and_each_warning_names_topic_reason_and_counts() -> None:
    rejections, warnings = _rejections(0.0)
    rejections.reject('/ft', Rejection(RejectionKind.NON_FINITE, 'wrench.force.x is nan'))
    rejections.reject('/joint_states', Rejection(RejectionKind.OVERSIZED, 'name has 5000 entries'))
    rejections.reject('/ft', Rejection(RejectionKind.NON_FINITE, 'wrench.torque.z is inf'))
    assert warnings == ['/ft: rejected: wrench.force.x is nan; so far: non_finite 1',
                        '/joint_states: rejected: name has 5000 entries; so far: oversized 1, non_finite 1',
                        '/ft: rejected: wrench.torque.z is inf; so far: oversized 1, non_finite 2']
    assert rejections[RejectionKind.NON_FINITE] == 2 and rejections[RejectionKind.EMPTY] == 0
    assert rejections.total == 3
    assert str(Rejection(RejectionKind.EMPTY, 'name is empty')) == 'empty: name is empty'


def test_a_flood_of_one_kind_on_one_topic_is_counted_but_warned_about_once_per_period() -> None:
    rejections, warnings = _rejections(math.inf)
    for _ in range(5):
        rejections.reject('/ft', Rejection(RejectionKind.NON_FINITE, 'wrench.force.x is nan'))
    rejections.reject('/ft', Rejection(RejectionKind.BAD_STAMP, 'header.stamp sec=-5 is not a time'))
    rejections.reject('/joint_states', Rejection(RejectionKind.NON_FINITE, 'position[0] is nan'))
    assert warnings == ['/ft: rejected: wrench.force.x is nan; so far: non_finite 1',
                        '/ft: rejected: header.stamp sec=-5 is not a time; so far: non_finite 5, bad_stamp 1',
                        '/joint_states: rejected: position[0] is nan; so far: non_finite 6, bad_stamp 1']
    assert rejections[RejectionKind.NON_FINITE] == 6


def test_the_exit_line_holds_the_counts_and_is_read_back_from_a_log_line() -> None:
    rejections, _ = _rejections(math.inf)
    assert rejections.exit_line() is None            # nothing refused: nothing written at exit
    for kind in (RejectionKind.UNKNOWN_NAME, RejectionKind.LENGTH_MISMATCH, RejectionKind.UNKNOWN_NAME):
        rejections.reject('jointdep/observations', Rejection(kind, 'x'))
    line = rejections.exit_line()
    assert line == REJECTIONS_AT_EXIT + 'length_mismatch 1, unknown_name 2'
    logged = f'[INFO] [1712.5] [belief_node]: {line}'
    assert read_exit_line(logged) == {'length_mismatch': 1, 'unknown_name': 2}
    assert read_exit_line('[INFO] [belief_node]: belief revision 3') is None
    assert read_exit_line(REJECTIONS_AT_EXIT + 'unknown_name 2, not_a_kind 4, oversized many') == {'unknown_name': 2}
