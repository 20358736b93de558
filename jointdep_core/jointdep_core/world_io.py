"""Reading, validating and writing YAML world files; every error names the source, key path and problem."""

from __future__ import annotations

import math
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from jointdep_core.world_types import JOINT_TYPES, FeedbackRange, Grasp, Joint, Lock, World, WorldError

__all__ = ['builtin_names', 'load_world', 'parse_world', 'world_to_dict', 'world_to_yaml']

JOINT_KEYS = ('type', 'lower', 'upper', 'position', 'axis', 'object', 'parent', 'friction', 'feedback')
DEFAULT_AXIS = {'revolute': (0.0, 0.0, 1.0), 'prismatic': (1.0, 0.0, 0.0)}
GRASP_KEYS = ('joint', 'position', 'approach', 'up')


def builtin_names() -> tuple[str, ...]:
    """Names of the worlds shipped with jointdep_core, sorted."""
    folder = resources.files('jointdep_core') / 'worlds'
    return tuple(sorted(item.name[:-5] for item in folder.iterdir() if item.name.endswith('.yaml')))


def load_world(source: str | Path) -> World:
    """Load a built-in world by name or a YAML world file by path."""
    if isinstance(source, str) and source in builtin_names():
        text = (resources.files('jointdep_core') / 'worlds' / f'{source}.yaml').read_text(encoding='utf-8')
        return parse_world(_parse_yaml(text, source), source)
    path = Path(source)
    try:
        text = path.read_text(encoding='utf-8')
    except FileNotFoundError:
        raise WorldError(
            f'{source}: no such file and not a built-in world (built-ins: {", ".join(builtin_names())})'
        ) from None
    except OSError as exc:
        raise WorldError(f'{source}: cannot read: {exc}') from exc
    return parse_world(_parse_yaml(text, str(path)), str(path))


def _parse_yaml(text: str, source: str) -> Any:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise WorldError(f'{source}: not valid YAML: {exc}') from exc


def parse_world(data: Any, source: str = '<dict>') -> World:
    """Validate the world-file structure `data` (a mapping) and build the World."""
    top = _mapping(data, source, '<top>')
    _known_keys(top, ('name', 'joints', 'locks', 'grasp'), source, '')
    name = _string(_required(top, 'name', source, ''), source, 'name')
    joints_data = _mapping(_required(top, 'joints', source, ''), source, 'joints')
    if not joints_data:
        raise WorldError(f'{source}: joints: a world needs at least one joint')
    joints = tuple(_joint(str(key), value, source) for key, value in joints_data.items())
    _check_joint_relations(joints, source)
    locks_data = top.get('locks', [])
    if locks_data is None:
        locks_data = []
    if not isinstance(locks_data, list):
        raise WorldError(f'{source}: locks: expected a list, got {type(locks_data).__name__}')
    by_name = {joint.name: joint for joint in joints}
    locks = tuple(_lock(index, value, by_name, source) for index, value in enumerate(locks_data))
    seen: set[tuple[str, str]] = set()
    for index, lock in enumerate(locks):
        if (lock.slave, lock.master) in seen:
            raise WorldError(f'{source}: locks[{index}]: a second lock of {lock.slave!r} by {lock.master!r}')
        seen.add((lock.slave, lock.master))
    grasp_data = top.get('grasp')
    grasp = None if grasp_data is None else _grasp(grasp_data, by_name, source)
    return World(name, joints, locks, grasp)


def _grasp(data: Any, joints: Mapping[str, Joint], source: str) -> Grasp:
    """The optional grasp entry: a known joint, a place (default: the joint's) and an orthonormal gripper frame."""
    entry = _mapping(data, source, 'grasp')
    _known_keys(entry, GRASP_KEYS, source, 'grasp')
    name = _string(_required(entry, 'joint', source, 'grasp'), source, 'grasp.joint')
    if name not in joints:
        raise WorldError(f'{source}: grasp.joint: unknown joint {name!r}; known joints: {", ".join(joints)}')
    joint = joints[name]
    position = _vector(entry.get('position', list(joint.position)), source, 'grasp.position')
    approach = _unit(_vector(entry.get('approach', [-c for c in joint.axis]), source, 'grasp.approach'),
                     source, 'grasp.approach')
    up = _vector(entry.get('up', [0.0, 0.0, 1.0]), source, 'grasp.up')
    along = sum(a * b for a, b in zip(up, approach))
    orthogonal = _unit(tuple(u - along * a for u, a in zip(up, approach)), source, 'grasp.up',
                       f'{list(up)} is parallel to the approach {list(approach)}')
    return Grasp(name, position, approach, (orthogonal[0], orthogonal[1], orthogonal[2]))


def _unit(vector: tuple[float, ...], source: str, path: str, problem: str = '') -> tuple[float, float, float]:
    """`vector` scaled to length 1; WorldError naming `path` when it has (almost) no length."""
    norm = math.sqrt(sum(c * c for c in vector))
    if norm < 1e-6:
        raise WorldError(f'{source}: {path}: {problem or f"the direction {list(vector)} has zero length"}')
    return (vector[0] / norm, vector[1] / norm, vector[2] / norm)


def _joint(name: str, data: Any, source: str) -> Joint:
    path = f'joints.{name}'
    entry = _mapping(data, source, path)
    _known_keys(entry, JOINT_KEYS, source, path)
    kind = _string(_required(entry, 'type', source, path), source, f'{path}.type')
    if kind not in JOINT_TYPES:
        raise WorldError(f'{source}: {path}.type: {kind!r} is not one of {", ".join(JOINT_TYPES)}')
    lower = _number(_required(entry, 'lower', source, path), source, f'{path}.lower')
    upper = _number(_required(entry, 'upper', source, path), source, f'{path}.upper')
    if lower >= upper:
        raise WorldError(f'{source}: {path}.lower: lower {lower} must be below upper {upper}')
    position = _vector(_required(entry, 'position', source, path), source, f'{path}.position')
    axis = _vector(entry.get('axis', DEFAULT_AXIS[kind]), source, f'{path}.axis')
    norm = math.sqrt(sum(c * c for c in axis))
    if norm < 1e-9:
        raise WorldError(f'{source}: {path}.axis: the axis {list(axis)} has zero length')
    unit = (axis[0] / norm, axis[1] / norm, axis[2] / norm)
    obj = _string(entry.get('object', name), source, f'{path}.object')
    parent_value = entry.get('parent')
    parent = None if parent_value is None else _string(parent_value, source, f'{path}.parent')
    friction = _number(entry.get('friction', 0.0), source, f'{path}.friction')
    if friction < 0.0:
        raise WorldError(f'{source}: {path}.friction: must be >= 0, got {friction}')
    feedback_data = entry.get('feedback', [])
    if not isinstance(feedback_data, list):
        raise WorldError(f'{source}: {path}.feedback: expected a list, got {type(feedback_data).__name__}')
    feedback = tuple(_feedback(f'{path}.feedback[{index}]', value, lower, upper, source)
                     for index, value in enumerate(feedback_data))
    return Joint(name, kind, lower, upper, position, unit, obj, parent, friction, feedback)


def _feedback(path: str, data: Any, lower: float, upper: float, source: str) -> FeedbackRange:
    entry = _mapping(data, source, path)
    _known_keys(entry, ('from', 'to', 'friction'), source, path)
    start = _number(_required(entry, 'from', source, path), source, f'{path}.from')
    end = _number(_required(entry, 'to', source, path), source, f'{path}.to')
    friction = _number(_required(entry, 'friction', source, path), source, f'{path}.friction')
    if start >= end:
        raise WorldError(f'{source}: {path}: from {start} must be below to {end}')
    if start < lower or end > upper:
        raise WorldError(f'{source}: {path}: [{start}, {end}] lies outside the joint range [{lower}, {upper}]')
    if friction < 0.0:
        raise WorldError(f'{source}: {path}.friction: must be >= 0, got {friction}')
    return FeedbackRange(start, end, friction)


def _check_joint_relations(joints: tuple[Joint, ...], source: str) -> None:
    names = [joint.name for joint in joints]
    for index, joint in enumerate(joints):
        if joint.parent is not None and joint.parent not in names:
            raise WorldError(f'{source}: joints.{joint.name}.parent: unknown joint {joint.parent!r}; '
                             f'known joints: {", ".join(names)}')
        if joint.parent == joint.name:
            raise WorldError(f'{source}: joints.{joint.name}.parent: a joint cannot carry itself')
        for other in joints[:index]:
            if math.dist(joint.position, other.position) < 1e-6:
                raise WorldError(f'{source}: joints.{joint.name}.position: coincides with joints.{other.name}'
                                 '.position (the dependency prior needs distinct joint positions)')
    parents = {joint.name: joint.parent for joint in joints}
    for joint in joints:
        visited = {joint.name}
        current = joint.parent
        while current is not None:
            if current in visited:
                raise WorldError(f'{source}: joints.{joint.name}.parent: the parent chain forms a cycle')
            visited.add(current)
            current = parents[current]


def _lock(index: int, data: Any, joints: Mapping[str, Joint], source: str) -> Lock:
    path = f'locks[{index}]'
    entry = _mapping(data, source, path)
    _known_keys(entry, ('slave', 'master', 'free_when'), source, path)
    slave = _string(_required(entry, 'slave', source, path), source, f'{path}.slave')
    master = _string(_required(entry, 'master', source, path), source, f'{path}.master')
    for role, name in (('slave', slave), ('master', master)):
        if name not in joints:
            raise WorldError(f'{source}: {path}.{role}: unknown joint {name!r}; '
                             f'known joints: {", ".join(joints)}')
    if slave == master:
        raise WorldError(f'{source}: {path}: joint {slave!r} cannot lock itself')
    ranges_data = _required(entry, 'free_when', source, path)
    if not isinstance(ranges_data, list) or not ranges_data:
        raise WorldError(f'{source}: {path}.free_when: expected a non-empty list of [lower, upper] ranges')
    master_joint = joints[master]
    ranges: list[tuple[float, float]] = []
    for number, item in enumerate(ranges_data):
        item_path = f'{path}.free_when[{number}]'
        if not isinstance(item, list) or len(item) != 2:
            raise WorldError(f'{source}: {item_path}: expected [lower, upper], got {item!r}')
        low = _number(item[0], source, f'{item_path}[0]')
        high = _number(item[1], source, f'{item_path}[1]')
        if low >= high:
            raise WorldError(f'{source}: {item_path}: lower {low} must be below upper {high}')
        if low < master_joint.lower or high > master_joint.upper:
            raise WorldError(f'{source}: {item_path}: [{low}, {high}] lies outside the range '
                             f'[{master_joint.lower}, {master_joint.upper}] of master {master!r}')
        ranges.append((low, high))
    ordered = sorted(ranges)
    for (_, first_high), (second_low, _) in zip(ordered, ordered[1:]):
        if second_low <= first_high:
            raise WorldError(f'{source}: {path}.free_when: ranges overlap at {second_low}')
    return Lock(slave, master, tuple(ranges))


def _mapping(value: Any, source: str, path: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise WorldError(f'{source}: {path}: expected a mapping, got {type(value).__name__}')
    return value


def _known_keys(entry: Mapping[str, Any], allowed: tuple[str, ...], source: str, path: str) -> None:
    for key in entry:
        if key not in allowed:
            where = f'{path}.{key}' if path else str(key)
            raise WorldError(f'{source}: {where}: unknown key; allowed keys: {", ".join(allowed)}')


def _required(entry: Mapping[str, Any], key: str, source: str, path: str) -> Any:
    if key not in entry:
        where = f'{path}.{key}' if path else key
        raise WorldError(f'{source}: {where}: missing required key')
    return entry[key]


def _string(value: Any, source: str, path: str) -> str:
    if not isinstance(value, str) or not value:
        raise WorldError(f'{source}: {path}: expected a non-empty string, got {value!r}')
    return value


def _number(value: Any, source: str, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise WorldError(f'{source}: {path}: expected a number, got {type(value).__name__} {value!r}')
    number = float(value)
    if not math.isfinite(number):
        raise WorldError(f'{source}: {path}: must be finite, got {number}')
    return number


def _vector(value: Any, source: str, path: str) -> tuple[float, float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise WorldError(f'{source}: {path}: expected a list of 3 numbers, got {value!r}')
    x, y, z = (_number(item, source, f'{path}[{index}]') for index, item in enumerate(value))
    return (x, y, z)


def world_to_dict(world: World) -> dict[str, Any]:
    """The world-file structure of `world`; parse_world of it gives an equal World."""
    joints: dict[str, Any] = {}
    for joint in world.joints:
        entry: dict[str, Any] = {'type': joint.type, 'lower': joint.lower, 'upper': joint.upper,
                                 'position': list(joint.position), 'axis': list(joint.axis),
                                 'object': joint.object, 'friction': joint.friction}
        if joint.parent is not None:
            entry['parent'] = joint.parent
        if joint.feedback:
            entry['feedback'] = [{'from': band.lower, 'to': band.upper, 'friction': band.friction}
                                 for band in joint.feedback]
        joints[joint.name] = entry
    locks = [{'slave': lock.slave, 'master': lock.master, 'free_when': [list(r) for r in lock.free_when]}
             for lock in world.locks]
    data: dict[str, Any] = {'name': world.name, 'joints': joints, 'locks': locks}
    if world.grasp is not None:
        data['grasp'] = {'joint': world.grasp.joint, 'position': list(world.grasp.position),
                         'approach': list(world.grasp.approach), 'up': list(world.grasp.up)}
    return data


def world_to_yaml(world: World) -> str:
    """`world` as YAML world-file text, joints in file order."""
    return yaml.safe_dump(world_to_dict(world), sort_keys=False, default_flow_style=None)
