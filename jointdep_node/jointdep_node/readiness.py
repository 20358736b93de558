"""A node's readiness as a ROS fact: latched on its private topic `~/ready`, and the clients that wait for it.

Every node of the graph publishes a jointdep_msgs/Readiness at its start (ready, or what it still waits
for) and again whenever that changes, reliable and transient-local with keep-last 1, so a client that
joins late sees the current state at once. `jointdep explore`, the graph runner and the tests wait on
these topics (`ReadinessWatch`, `wait_ready`), never on a log line.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Mapping

from rclpy.node import Node

from jointdep_msgs.msg import Readiness as ReadinessMsg
from jointdep_node.context import PrivateNode
from jointdep_node.names import READY, readiness_of
from jointdep_node.qos import state_qos

__all__ = ['NOT_HEARD', 'Readiness', 'ReadinessWatch', 'wait_ready']

NOT_HEARD = 'its readiness (not heard from yet)'


class Readiness:
    """The readiness `node` publishes on `~/ready`: the conditions it waits for at its start, each `met` later.

    `conditions` map a key to what is waited for, as a person reads it (`robot='joint states on /joint_states'`,
    later `met('robot')`); none: ready at once.
    """

    def __init__(self, node: Node, **conditions: str) -> None:
        self._node = node
        self._waiting = dict(conditions)
        self._publisher = node.create_publisher(ReadinessMsg, READY, state_qos())
        self._publish()

    @property
    def ready(self) -> bool:
        """Nothing left to wait for."""
        return not self._waiting

    @property
    def waiting(self) -> list[str]:
        """What the node still waits for."""
        return list(self._waiting.values())

    def met(self, key: str) -> None:
        """Condition `key` holds from now on; published (and logged) if it was waited for."""
        if self._waiting.pop(key, None) is not None:
            self._publish()

    def waiting_for(self, conditions: Mapping[str, str]) -> None:
        """All the node waits for now (key -> text, as at the start), for a node that checks its conditions
        afresh; published if a condition or its text changed."""
        if dict(conditions) != self._waiting:
            self._waiting = dict(conditions)
            self._publish()

    def _publish(self) -> None:
        """Publish the current state."""
        msg = ReadinessMsg(node=self._node.get_fully_qualified_name(), ready=not self._waiting,
                           waiting_for=list(self._waiting.values()))
        msg.header.stamp = self._node.get_clock().now().to_msg()
        self._publisher.publish(msg)
        self._node.get_logger().info(f'waiting for {"; ".join(msg.waiting_for)}' if self._waiting else 'ready')


class ReadinessWatch:
    """The latest readiness of the nodes `names` (relative to `node`'s namespace, e.g. 'oracle_node')."""

    def __init__(self, node: Node, names: Iterable[str]) -> None:
        self._node = node
        self.latest: dict[str, ReadinessMsg | None] = dict.fromkeys(names)
        self._subscriptions = [node.create_subscription(ReadinessMsg, readiness_of(name),
                                                        functools.partial(self.latest.__setitem__, name), state_qos())
                               for name in self.latest]

    @property
    def ready(self) -> bool:
        """Every watched node has said it is ready."""
        return all(msg is not None and msg.ready for msg in self.latest.values())

    def waiting(self) -> dict[str, list[str]]:
        """node -> what it still waits for, of the nodes not ready (NOT_HEARD for one not heard from)."""
        return {name: [NOT_HEARD] if msg is None else list(msg.waiting_for)
                for name, msg in self.latest.items() if msg is None or not msg.ready}

    def describe(self) -> str:
        """The nodes not ready and what each waits for, one `node: what; what` per line."""
        return '\n'.join(f'{name}: {"; ".join(what)}' for name, what in self.waiting().items())

    def close(self) -> None:
        """Stop listening."""
        for subscription in self._subscriptions:
            self._node.destroy_subscription(subscription)
        self._subscriptions = []


def wait_ready(private: PrivateNode, names: Iterable[str], timeout: float) -> dict[str, ReadinessMsg]:
    """Spin `private` until every node of `names` is ready; their readiness, or TimeoutError naming each node
    not ready and what it waits for after `timeout` s."""
    watch = ReadinessWatch(private.node, names)
    try:
        if not private.spin_until(lambda: watch.ready, timeout):
            raise TimeoutError(f'not ready within {timeout:g} s:\n{watch.describe()}')
        return {name: msg for name, msg in watch.latest.items() if msg is not None}
    finally:
        watch.close()
