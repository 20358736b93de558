"""Whether a graph has its names to itself: the one rule `jointdep explore` stops on when it does not.

Two graphs on one ROS domain and namespace share every name: each maxce_node's goals reach both
MoveJoints servers, each cpd_node hears both simulators, and a run learns from motions it did not
make. A graph is not alone when a topic one of its nodes owns has a second publisher of that node's
name (a copy of the node: another graph's, or a second fake_pr2), when its MoveJoints action has a
second server of any name, or when messages of another exploration arrive. A stranger's messages on
these topics are not counted here: every node checks its input and refuses what is malformed, while
a copy of a node sends valid messages of another run, which no check of one message can refuse. An
action server is counted by the publishers of its `_action/status` topic, which every server has.

A node that died leaves its endpoints in the ROS graph until its DDS lease runs out; `forget` takes
the endpoints of a node that is known to be dead (by their ids) out of every later count, so a
respawned node is not taken for a second graph. A checker that cannot know which node died (maxce_node,
however it was started: `jointdep run`, the launch file) counts an endpoint only once it has seen it
for `settle` seconds, longer than the lease: a dead node's endpoints are gone by then, and its
restart, started after it died, is younger than that.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

from rclpy.node import Node

from jointdep_node.names import ARM_MOVE, BELIEF, FELT, JOINT_STATES, OBSERVATIONS, SEGMENTS, SIM_MOVE
from jointdep_ros.robots import Robot

__all__ = ['OwnedName', 'Crowding', 'any_graph_names', 'crowded_message', 'owned_names']

ACTION_STATUS = '/_action/status'   # the topic every action server publishes its goals' status on


@dataclass(frozen=True)
class OwnedName:
    """A topic (or action) one node of the graph owns: one publisher of the owner's name (one server) at most."""

    name: str        # relative to the graph's namespace
    owner: str       # the node that publishes or serves it
    what: str        # what the endpoints are, plural (`MoveJoints servers`)
    action: bool = False

    @property
    def topic(self) -> str:
        """The topic whose publishers are counted."""
        return self.name + ACTION_STATUS if self.action else self.name


def owned_names(robot: Robot, *, use_changepoints: bool) -> tuple[OwnedName, ...]:
    """The names `jointdep explore` starts exactly one owner of, for `robot`."""
    names = [OwnedName(JOINT_STATES, 'fake_pr2', 'joint state publishers'),
             OwnedName(SIM_MOVE, 'fake_pr2', 'MoveJoints servers', action=True),
             OwnedName(OBSERVATIONS, 'maxce_node', 'observation publishers'),
             OwnedName(BELIEF, 'belief_node', 'belief publishers')]
    if Robot(robot) is Robot.PR2:
        names += [OwnedName(FELT, 'proprioception_node', 'furniture joint state publishers'),
                  OwnedName(ARM_MOVE, 'arm_mover', 'MoveJoints servers', action=True)]
    if use_changepoints:
        names.append(OwnedName(SEGMENTS, 'cpd_node', 'segmentation publishers'))
    return tuple(names)


def any_graph_names(move_action: str) -> tuple[OwnedName, ...]:
    """The names of a graph of any robot, and the MoveJoints action `move_action`: what a node that does not know
    which robot its graph talks to checks (a name its graph does not use has no owner, never a second one)."""
    names = owned_names(Robot.PR2, use_changepoints=True)
    if all(owned.name != move_action for owned in names):
        names += (OwnedName(move_action, 'the mover', 'MoveJoints servers', action=True),)
    return names


class Crowding:
    """Counts, on `node`'s view of the ROS graph, the endpoints of each owned name beyond its one owner; only
    endpoints seen for `settle` seconds [wall] or longer in the counts so far are counted (see the module)."""

    def __init__(self, node: Node, owned: Sequence[OwnedName], *, settle: float = 0.0) -> None:
        self.node = node
        self.owned = tuple(owned)
        self.settle = settle
        self._dead: set[tuple[int, ...]] = set()
        self._since: dict[tuple[int, ...], float] = {}     # endpoint id -> when a count first saw it [s, monotonic]

    def _endpoints(self, owned: OwnedName) -> list[tuple[str, tuple[int, ...]]]:
        """(node name, endpoint id) of every live publisher of `owned`'s topic."""
        found = ((info.node_name, tuple(info.endpoint_gid)) for info in self.node.get_publishers_info_by_topic(
            owned.topic))
        return [(name, gid) for name, gid in found if gid not in self._dead]

    def forget(self, node_name: str) -> None:
        """`node_name` died: its endpoints still in the graph are its ghosts, not another graph's."""
        for owned in self.owned:
            self._dead.update(gid for name, gid in self._endpoints(owned) if name == node_name)

    def problems(self) -> list[str]:
        """`2 MoveJoints servers on /fake_pr2/move_joints` for every owned name with more than one owner."""
        now = time.monotonic()
        endpoints = {owned: self._endpoints(owned) for owned in self.owned}
        seen = {gid for found in endpoints.values() for _, gid in found}
        self._since = {gid: self._since.get(gid, now) for gid in seen}      # an endpoint that left starts again
        found = []
        for owned, present in endpoints.items():
            count = sum(1 for name, gid in present if (owned.action or name == owned.owner)
                        and now - self._since[gid] >= self.settle)
            if count > 1:
                resolved = self.node.resolve_topic_name(owned.name)
                found.append(f'{count} {owned.what} on {resolved}')
        return found


def crowded_message(problems: Sequence[str], *, domain: int, namespace: str) -> str:
    """The error that stops a graph that is not alone: what was found, where, and the two ways out."""
    where = f"namespace {namespace}" if namespace.strip('/') else 'the root namespace'
    return (f'another graph is on the names of this one (ROS domain {domain}, {where}): {"; ".join(problems)}. '
            'Its motions and observations would be mixed into this run, so the run stops here; start each graph '
            'in a namespace of its own (jointdep explore --namespace NAME; ros2 launch or jointdep run: '
            '--ros-args -r __ns:=/NAME), or in another ROS_DOMAIN_ID')
