"""URDF text for the furniture of a World: one fixed-base body per piece, each joint at its world place.

A piece is a furniture object together with every joint mounted on it (through `parent`). Its base
link, the carcass, sits at the world origin. Every link frame is parallel to the world frame when
all joints are at their lower limits, so a joint's URDF origin is its world position minus its
parent's and its URDF axis is the world axis. The URDF joint variable is offset by the lower limit
(URDF 0 = world `lower`), which is the configuration the world's positions describe.

The links have no collision shapes (the gripper is attached by a constraint, nothing else touches
them), their centres of mass lie on their joint axes (no gravity or inertial coupling between
joints) and they carry simple boxes as visuals for anyone who opens the world in a GUI.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

from jointdep_core.world import Joint, World

from jointdep_sim.errors import SimulationError

__all__ = ['BASE_LINK', 'Piece', 'link_name', 'pieces', 'piece_urdf']

BASE_LINK = 'carcass'
MAIN_PART = (2.0, 0.1)       # mass [kg] and inertia [kg m^2] of a door or drawer (a joint without parent)
MOUNTED_PART = (0.1, 2e-4)   # of a key or handle with its lock cylinder (a joint mounted on another one)
_BIG = 1e6                   # URDF effort and velocity limits: the simulation sets the real motors


@dataclass(frozen=True)
class Piece:
    """One pybullet body: the furniture object `name` and its joints, every parent before its children."""

    name: str
    joints: tuple[str, ...]


def link_name(joint: str) -> str:
    """The URDF link moved by `joint`."""
    return f'{joint}.part'


def pieces(world: World) -> tuple[Piece, ...]:
    """The world's joints grouped into bodies: by the object of each joint's topmost ancestor."""
    by_name = {joint.name: joint for joint in world.joints}
    groups: dict[str, list[str]] = {}
    for joint in world.joints:
        groups.setdefault(by_name[_root(joint, by_name, world.name)].object, []).append(joint.name)
    result = []
    for name, members in groups.items():
        ordered: list[str] = []
        for member in members:
            chain = [member]
            while (parent := by_name[chain[-1]].parent) is not None:
                chain.append(parent)
            ordered += [joint for joint in reversed(chain) if joint not in ordered]
        result.append(Piece(name, tuple(ordered)))
    return tuple(result)


def _root(joint: Joint, by_name: dict[str, Joint], source: str) -> str:
    """Name of the topmost joint of the chain of parents above `joint` (itself when it has none)."""
    seen = [joint.name]
    while (parent := by_name[seen[-1]].parent) is not None:
        if parent not in by_name:
            raise SimulationError(f'{source}: joints.{seen[-1]}.parent: unknown joint {parent!r}')
        if parent in seen:
            raise SimulationError(f'{source}: joints.{joint.name}.parent: cycle {" -> ".join(seen + [parent])}')
        seen.append(parent)
    return seen[-1]


def piece_urdf(world: World, piece: Piece) -> str:
    """URDF text of `piece`: the carcass, then one link and one joint per joint of the piece."""
    robot = ET.Element('robot', name=piece.name)
    for colour, rgba in (('wood', '0.6 0.45 0.3 1'), ('front', '0.8 0.7 0.5 1'), ('metal', '0.7 0.7 0.75 1')):
        ET.SubElement(ET.SubElement(robot, 'material', name=colour), 'color', rgba=rgba)
    joints = [world.joint(name) for name in piece.joints]
    carcass = ET.SubElement(robot, 'link', name=BASE_LINK)
    fixed = ET.SubElement(carcass, 'inertial')
    ET.SubElement(fixed, 'mass', value='0')
    ET.SubElement(fixed, 'inertia', ixx='0', iyy='0', izz='0', ixy='0', ixz='0', iyz='0')
    roots = [joint for joint in joints if joint.parent is None]
    centre = [sum(joint.position[k] for joint in roots) / len(roots) for k in range(3)]
    _box(carcass, (centre[0] + 0.25, centre[1], centre[2]), (0.45, 0.7, 0.7), 'wood')
    for joint in joints:
        parent = world.joint(joint.parent) if joint.parent is not None else None
        origin = joint.position if parent is None else tuple(
            a - b for a, b in zip(joint.position, parent.position, strict=True))
        element = ET.SubElement(robot, 'joint', name=joint.name, type=joint.type)
        ET.SubElement(element, 'parent', link=BASE_LINK if parent is None else link_name(parent.name))
        ET.SubElement(element, 'child', link=link_name(joint.name))
        ET.SubElement(element, 'origin', xyz=_triple(origin), rpy='0 0 0')
        ET.SubElement(element, 'axis', xyz=_triple(joint.axis))
        ET.SubElement(element, 'limit', lower='0', upper=repr(joint.upper - joint.lower),
                      effort=repr(_BIG), velocity=repr(_BIG))
        link = ET.SubElement(robot, 'link', name=link_name(joint.name))
        mass, inertia = MAIN_PART if parent is None else MOUNTED_PART
        inertial = ET.SubElement(link, 'inertial')
        ET.SubElement(inertial, 'origin', xyz='0 0 0', rpy='0 0 0')
        ET.SubElement(inertial, 'mass', value=repr(mass))
        ET.SubElement(inertial, 'inertia', ixx=repr(inertia), iyy=repr(inertia), izz=repr(inertia),
                      ixy='0', ixz='0', iyz='0')
        _part_visual(link, joint, parent is None)
    return ET.tostring(robot, encoding='unicode')


def _part_visual(link: ET.Element, joint: Joint, main: bool) -> None:
    """A box for the part: a drawer behind its front, a door panel beside its hinge, a small lever."""
    ax, ay, az = joint.axis
    if not main:
        _box(link, (0.0, 0.0, 0.0), (0.02, 0.08, 0.015), 'metal')
    elif joint.type == 'prismatic':
        _box(link, (-0.2 * ax, -0.2 * ay, -0.2 * az), (0.4, 0.4, 0.15), 'front')
    else:
        _box(link, (0.0, 0.25, 0.0) if abs(ay) < 0.9 else (0.0, 0.0, 0.25), (0.02, 0.5, 0.6), 'front')


def _box(link: ET.Element, xyz: tuple[float, ...] | list[float], size: tuple[float, float, float],
         material: str) -> None:
    """Append a box visual to `link`."""
    visual = ET.SubElement(link, 'visual')
    ET.SubElement(visual, 'origin', xyz=_triple(xyz), rpy='0 0 0')
    ET.SubElement(ET.SubElement(visual, 'geometry'), 'box', size=_triple(size))
    ET.SubElement(visual, 'material', name=material)


def _triple(values: tuple[float, ...] | list[float]) -> str:
    """Three numbers as URDF writes them."""
    return ' '.join(repr(float(v)) for v in values)
