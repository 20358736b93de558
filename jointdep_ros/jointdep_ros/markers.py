"""RViz markers of a belief: an arrow from each likely master to its slave, opacity = probability, labels."""

from __future__ import annotations

from collections.abc import Mapping

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Vector3
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from jointdep_core.belief import INDEPENDENT
from jointdep_core.hypotheses import parse_candidate
from jointdep_core.world_types import World

__all__ = ['belief_markers']

NAMESPACE = 'jointdep_belief'


def belief_markers(world: World, posteriors: Mapping[str, Mapping[str, float]], *, frame: str, stamp: Time,
                   threshold: float) -> MarkerArray:
    """DELETEALL, then per slave an arrow from every master with P >= threshold and a text label."""
    markers = [Marker(action=Marker.DELETEALL, ns=NAMESPACE)]
    for slave, posterior in posteriors.items():
        end = Point(**dict(zip('xyz', world.joint(slave).position)))
        best, best_p = max(posterior.items(), key=lambda item: item[1])
        for candidate, probability in posterior.items():
            masters = parse_candidate(candidate)
            if masters is None or probability < threshold:
                continue
            for master in sorted(masters):      # a pair of masters: an arrow from each
                start = Point(**dict(zip('xyz', world.joint(master).position)))
                markers.append(Marker(
                    ns=NAMESPACE, id=len(markers), type=Marker.ARROW, action=Marker.ADD, points=[start, end],
                    scale=Vector3(x=0.01, y=0.02, z=0.03),
                    color=ColorRGBA(r=1.0, g=0.4, b=0.0, a=float(probability))))
        label = f'{slave}: {"independent" if best == INDEPENDENT else "<- " + best} {best_p:.2f}'
        markers.append(Marker(
            ns=NAMESPACE, id=len(markers), type=Marker.TEXT_VIEW_FACING, action=Marker.ADD, text=label,
            scale=Vector3(z=0.03), color=ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0)))
        markers[-1].pose.position = Point(x=end.x, y=end.y, z=end.z + 0.05)
    for marker in markers:
        marker.header.frame_id, marker.header.stamp = frame, stamp
    return MarkerArray(markers=markers)
