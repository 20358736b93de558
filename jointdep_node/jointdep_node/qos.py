"""QoS profiles of the jointdep topics: latched state topics, never-dropped observations, sensor streams."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ['ACTION_HISTORY', 'BELIEF_HISTORY', 'JOINT_STATE_DEPTH', 'OBSERVATION_DEPTH', 'REFUSAL_HISTORY',
           'SERVICE_DEPTH', 'WRENCH_DEPTH', 'latest_qos', 'observation_qos', 'sensor_qos', 'service_qos', 'state_qos']

# Observations a publisher keeps for late joiners: more than any exploration makes.
OBSERVATION_DEPTH = 10000
# Beliefs the belief node keeps for late joiners, so a monitor joining late still sees the whole run.
BELIEF_HISTORY = 1000
# Actions the explorer keeps for late joiners.
ACTION_HISTORY = 1000
# Goal refusals a MoveJoints server keeps for clients whose subscription matches late: more than the refused
# goals its clients send before they read the reason (a handshake every 2 s each, one real goal at a time).
REFUSAL_HISTORY = 50
# Sensor stream queues, publishers and subscribers alike: a reader that falls 20 s of wall time behind (a busy
# machine) loses nothing. Joint states: 200 s of 100 Hz, 20 s at 10 x real time; wrench: 20 s of 1 kHz.
JOINT_STATE_DEPTH = 20000
WRENCH_DEPTH = 20000
# Requests a service (and responses a client) queues: ROS's default of 10 dropped all but 10 of 20 concurrent
# resets and most of 200 concurrent oracle queries (forwarded to the simulator's service).
SERVICE_DEPTH = 1000


def state_qos(depth: int = 1) -> QoSProfile:
    """State topics (segments, belief): reliable and transient-local, so a late joiner gets the last `depth`."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def observation_qos() -> QoSProfile:
    """Observations: reliable with a deep history, volatile.

    A restarted belief node does not get old observations replayed (they would undo a reset); the
    explorer publishes again what belief_node's state does not hold (see maxce_node).
    """
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=OBSERVATION_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


def sensor_qos(depth: int = 1000) -> QoSProfile:
    """High-rate sensor streams (/joint_states, F/T): reliable, volatile, deep enough for 1 kHz bursts."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


def service_qos() -> QoSProfile:
    """Services and their clients: reliable, volatile, with room for many concurrent requests (SERVICE_DEPTH)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=SERVICE_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def latest_qos() -> QoSProfile:
    """Subscriptions that only need the newest sample (current configuration): best effort matches any publisher."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5,
                      reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
