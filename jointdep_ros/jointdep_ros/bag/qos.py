"""QoS profiles between rclpy, rosbags' `Qos` records (what bag metadata stores) and metadata text.

Recording requests what every publisher offers (reliable or transient-local only when all of them
are), playback offers what the publishers offered when they all agreed, as `ros2 bag` does, so a
transient-local topic stays transient-local through a record/play cycle.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import yaml
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

from .errors import BagError

__all__ = ['parse_offered_qos', 'playback_profile', 'qos_from_profile', 'subscription_profile']

# Least writer history of a reliable, volatile topic a player publishes: none of a burst is overwritten unread
RELIABLE_DEPTH = 1000

_NS_PER_S = 1_000_000_000


def _qos_time(duration: Duration) -> QosTime:
    sec, nsec = divmod(duration.nanoseconds, _NS_PER_S)
    return QosTime(sec, nsec)


def qos_from_profile(profile: QoSProfile) -> Qos:
    """The rosbags record of an rclpy profile (e.g. a publisher's, from `get_publishers_info_by_topic`)."""
    return Qos(
        QosHistory[HistoryPolicy(profile.history).name],
        profile.depth,
        QosReliability[ReliabilityPolicy(profile.reliability).name],
        QosDurability[DurabilityPolicy(profile.durability).name],
        _qos_time(profile.deadline),
        _qos_time(profile.lifespan),
        QosLiveliness[LivelinessPolicy(profile.liveliness).name],
        _qos_time(profile.liveliness_lease_duration),
        profile.avoid_ros_namespace_conventions,
    )


def _all(offered: Sequence[Qos], attribute: str, value: object) -> bool:
    return bool(offered) and all(getattr(qos, attribute) == value for qos in offered)


def subscription_profile(offered: Sequence[Qos], *, depth: int) -> QoSProfile:
    """What a recorder requests to match every publisher: reliable/transient-local only if all offer it."""
    reliable = _all(offered, 'reliability', QosReliability.RELIABLE)
    latched = _all(offered, 'durability', QosDurability.TRANSIENT_LOCAL)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def playback_profile(offered: Sequence[Qos], *, default_depth: int = 10) -> QoSProfile:
    """What a player offers: the recorded reliability and durability when all publishers agreed.

    Otherwise (or with nothing recorded) reliable and volatile, which every subscriber accepts.
    The history depth is the largest recorded keep-last depth, or `default_depth` when publishers
    reported none (DDS discovery does not carry it, so bags from `ros2 bag record` hold 0). A reliable,
    volatile topic gets at least RELIABLE_DEPTH: a shallow writer history overwrites messages a slow
    reader has not yet acknowledged, and depth is not part of QoS matching.
    """
    best_effort = _all(offered, 'reliability', QosReliability.BEST_EFFORT)
    latched = _all(offered, 'durability', QosDurability.TRANSIENT_LOCAL)
    depth = max((qos.depth for qos in offered if qos.history == QosHistory.KEEP_LAST), default=0)
    depth = depth if depth > 0 else default_depth
    if not best_effort and not latched:
        depth = max(depth, RELIABLE_DEPTH)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def _policy(enum: Any, value: object, key: str) -> Any:
    """An enum member from metadata: an integer (metadata version <= 8) or a lower-case name (9)."""
    try:
        if isinstance(value, int):
            return enum(value)
        return enum[str(value).upper()]
    except (KeyError, ValueError):
        raise BagError(f'offered_qos_profiles: {key}: unknown value {value!r}') from None


def _depth(value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise BagError(f'offered_qos_profiles: depth: expected a count, got {value!r}')
    return value


def _time(item: dict[str, Any], key: str) -> QosTime:
    value = item.get(key, {'sec': 0, 'nsec': 0})
    try:
        return QosTime(int(value['sec']), int(value['nsec']))
    except (KeyError, TypeError, ValueError):
        raise BagError(f'offered_qos_profiles: {key}: expected {{sec, nsec}}, got {value!r}') from None


def parse_offered_qos(text: str | list[Any]) -> list[Qos]:
    """QoS records from what a bag stores per topic: YAML text (v8 and storage files) or a list (v9)."""
    if isinstance(text, list):
        items: Any = text
    elif not text.strip():
        return []
    else:
        try:
            items = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise BagError(f'offered_qos_profiles: not YAML: {exc}') from exc
    if not isinstance(items, list) or not all(isinstance(item, dict) for item in items):
        raise BagError(f'offered_qos_profiles: expected a list of profiles, got {items!r}')
    return [
        Qos(
            _policy(QosHistory, item.get('history', 3), 'history'),
            _depth(item.get('depth', 0)),
            _policy(QosReliability, item.get('reliability', 3), 'reliability'),
            _policy(QosDurability, item.get('durability', 3), 'durability'),
            _time(item, 'deadline'),
            _time(item, 'lifespan'),
            _policy(QosLiveliness, item.get('liveliness', 4), 'liveliness'),
            _time(item, 'liveliness_lease_duration'),
            bool(item.get('avoid_ros_namespace_conventions', False)),
        )
        for item in items
    ]
