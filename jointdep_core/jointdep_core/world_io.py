"""Reading, validating and writing YAML world files; every error names the source, key path and problem."""

from __future__ import annotations

import math
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from jointdep_core.world_types import (
    FeedbackRange, Grasp, Joint, Lock, World, WorldError, check_grasp, check_joint_type, check_known_joint,
    check_world,
)

__all__ = ['MAX_DEPTH', 'MAX_FILE_BYTES', 'WORLD_KEYS', 'builtin_names', 'load_world', 'parse_world', 'world_to_dict',
           'world_to_yaml']

# Every mapping of a world file (named as its key path reads in error messages) -> the keys the loader accepts.
WORLD_KEYS: Mapping[str, tuple[str, ...]] = {
    '<top>': ('name', 'joints', 'locks', 'grasp'),
    'joints.NAME': ('type', 'lower', 'upper', 'position', 'axis', 'object', 'parent', 'friction', 'feedback'),
    'joints.NAME.feedback[i]': ('from', 'to', 'friction'),
    'locks[i]': ('slave', 'master', 'free_when'),
    'grasp': ('joint', 'position', 'approach', 'up'),
}
DEFAULT_AXIS = {'revolute': (0.0, 0.0, 1.0), 'prismatic': (1.0, 0.0, 0.0)}
MAX_FILE_BYTES = 256 * 1024  # 64 joints, each with a few feedback ranges, take about 20 kB
MAX_DEPTH = 16               # nesting levels of YAML nodes, scalars included (a world file needs 6)
SHOWN = 60                   # characters of a bad value quoted in a message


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
        with path.open('rb') as stream:
            content = stream.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise WorldError(
            f'{source}: no such file and not a built-in world (built-ins: {", ".join(builtin_names())})'
        ) from None
    except OSError as exc:
        raise WorldError(f'{source}: cannot read: {exc}') from exc
    if len(content) > MAX_FILE_BYTES:
        raise WorldError(f'{source}: larger than {MAX_FILE_BYTES} bytes; a world file is a short YAML text')
    try:
        text = content.decode('utf-8')
    except UnicodeDecodeError as exc:
        raise WorldError(f'{source}: not a UTF-8 text file (byte 0x{content[exc.start]:02x} at offset '
                         f'{exc.start}); a world file is YAML text') from None
    return parse_world(_parse_yaml(text, str(path)), str(path))


class _TooDeep(Exception):
    """Raised by the loader when collections nest deeper than MAX_DEPTH."""


class _WorldLoader(yaml.SafeLoader):
    """PyYAML's safe loader that refuses duplicate keys and deep nesting (before Python's recursion limit)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: yaml.Node | None, index: object) -> yaml.Node | None:
        """Compose as PyYAML does, counting the nesting."""
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _TooDeep(self.peek_event().start_mark.line + 1)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        """Construct as PyYAML does, after refusing a key written twice (PyYAML would keep the last)."""
        seen: set[tuple[str, str]] = set()
        for key_node, _ in node.value:
            if isinstance(key_node, yaml.ScalarNode) and key_node.tag != 'tag:yaml.org,2002:merge':
                if (key_node.tag, key_node.value) in seen:
                    raise yaml.constructor.ConstructorError(
                        'while constructing a mapping', node.start_mark,
                        f'found the key {key_node.value!r} twice', key_node.start_mark)
                seen.add((key_node.tag, key_node.value))
        return super().construct_mapping(node, deep)


def _parse_yaml(text: str, source: str) -> Any:
    try:
        loader = _WorldLoader(text)
    except yaml.YAMLError as exc:   # the reader checks the characters first
        raise WorldError(f'{source}: not valid YAML: {exc}') from exc
    try:
        return loader.get_single_data()
    except _TooDeep as exc:
        raise WorldError(f'{source}: line {exc.args[0]}: nested deeper than {MAX_DEPTH} levels; '
                         'a world file needs 6') from None
    except yaml.YAMLError as exc:
        raise WorldError(f'{source}: not valid YAML: {exc}') from exc
    finally:
        loader.dispose()


def parse_world(data: Any, source: str = '<dict>') -> World:
    """Validate the world-file structure `data` (a mapping) and build the World."""
    if data is None:
        raise WorldError(f'{source}: empty; a world file is a YAML mapping with at least name and joints')
    top = _mapping(data, source, '<top>')
    _known_keys(top, '<top>', source, '')
    name = _string(_required(top, 'name', source, ''), source, 'name')
    joints_data = _mapping(_required(top, 'joints', source, ''), source, 'joints')
    joints = tuple(_joint(key, value, source) for key, value in joints_data.items())
    locks_data = top.get('locks', [])
    if locks_data is None:
        locks_data = []
    if not isinstance(locks_data, list):
        raise WorldError(f'{source}: locks: expected a list, got {type(locks_data).__name__}')
    locks = tuple(_lock(index, value, source) for index, value in enumerate(locks_data))
    check_world(name, joints, locks, source)
    _check_joint_relations(joints, source)
    grasp_data = top.get('grasp')
    grasp = None if grasp_data is None else _grasp(grasp_data, {joint.name: joint for joint in joints}, source)
    if grasp is not None:
        check_grasp(grasp, joints, source)
    return World(name, joints, locks, grasp)


def _grasp(data: Any, joints: Mapping[str, Joint], source: str) -> Grasp:
    """The optional grasp entry: a known joint, a place (default: the joint's) and an orthonormal gripper frame."""
    entry = _mapping(data, source, 'grasp')
    _known_keys(entry, 'grasp', source, 'grasp')
    name = _string(_required(entry, 'joint', source, 'grasp'), source, 'grasp.joint')
    check_known_joint(name, joints, source, 'grasp.joint')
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
    norm = math.hypot(*vector)
    if norm < 1e-6:
        raise WorldError(f'{source}: {path}: {problem or f"the direction {list(vector)} has zero length"}')
    return (vector[0] / norm, vector[1] / norm, vector[2] / norm)


def _joint(key: Any, data: Any, source: str) -> Joint:
    if not isinstance(key, str):
        raise WorldError(f'{source}: joints: the joint name {_shown(key)} is not a string (YAML read it as a '
                         f'{type(key).__name__}); write it in quotes')
    path = f'joints.{key}'
    entry = _mapping(data, source, path)
    _known_keys(entry, 'joints.NAME', source, path)
    kind = _string(_required(entry, 'type', source, path), source, f'{path}.type')
    check_joint_type(kind, source, f'{path}.type')
    lower = _number(_required(entry, 'lower', source, path), source, f'{path}.lower')
    upper = _number(_required(entry, 'upper', source, path), source, f'{path}.upper')
    position = _vector(_required(entry, 'position', source, path), source, f'{path}.position')
    axis = _vector(entry.get('axis', DEFAULT_AXIS[kind]), source, f'{path}.axis')
    norm = math.hypot(*axis)
    if norm < 1e-9:
        raise WorldError(f'{source}: {path}.axis: the axis {list(axis)} has zero length')
    unit = (axis[0] / norm, axis[1] / norm, axis[2] / norm)
    obj = _string(entry.get('object', key), source, f'{path}.object')
    parent_value = entry.get('parent')
    parent = None if parent_value is None else _string(parent_value, source, f'{path}.parent')
    friction = _number(entry.get('friction', 0.0), source, f'{path}.friction')
    feedback_data = entry.get('feedback', [])
    if not isinstance(feedback_data, list):
        raise WorldError(f'{source}: {path}.feedback: expected a list, got {type(feedback_data).__name__}')
    feedback = tuple(_feedback(f'{path}.feedback[{index}]', value, source) for index, value in enumerate(feedback_data))
    return Joint(key, kind, lower, upper, position, unit, obj, parent, friction, feedback)


def _feedback(path: str, data: Any, source: str) -> FeedbackRange:
    entry = _mapping(data, source, path)
    _known_keys(entry, 'joints.NAME.feedback[i]', source, path)
    start = _number(_required(entry, 'from', source, path), source, f'{path}.from')
    end = _number(_required(entry, 'to', source, path), source, f'{path}.to')
    friction = _number(_required(entry, 'friction', source, path), source, f'{path}.friction')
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


def _lock(index: int, data: Any, source: str) -> Lock:
    path = f'locks[{index}]'
    entry = _mapping(data, source, path)
    _known_keys(entry, 'locks[i]', source, path)
    slave = _string(_required(entry, 'slave', source, path), source, f'{path}.slave')
    master = _string(_required(entry, 'master', source, path), source, f'{path}.master')
    ranges_data = _required(entry, 'free_when', source, path)
    if not isinstance(ranges_data, list):
        raise WorldError(f'{source}: {path}.free_when: expected a non-empty list of [lower, upper] ranges')
    ranges: list[tuple[float, float]] = []
    for number, item in enumerate(ranges_data):
        item_path = f'{path}.free_when[{number}]'
        if not isinstance(item, list) or len(item) != 2:
            raise WorldError(f'{source}: {item_path}: expected [lower, upper], got {_shown(item)}')
        ranges.append((_number(item[0], source, f'{item_path}[0]'), _number(item[1], source, f'{item_path}[1]')))
    return Lock(slave, master, tuple(ranges))


def _mapping(value: Any, source: str, path: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise WorldError(f'{source}: {path}: expected a mapping, got {type(value).__name__}')
    return value


def _known_keys(entry: Mapping[str, Any], section: str, source: str, path: str) -> None:
    """WorldError for the first key of `entry` that WORLD_KEYS[section] does not list."""
    allowed = WORLD_KEYS[section]
    for key in entry:
        if key not in allowed:
            where = f'{path}.{key}' if path else str(key)
            raise WorldError(f'{source}: {where}: unknown key; allowed keys: {", ".join(allowed)}')


def _required(entry: Mapping[str, Any], key: str, source: str, path: str) -> Any:
    if key not in entry:
        where = f'{path}.{key}' if path else key
        raise WorldError(f'{source}: {where}: missing required key')
    return entry[key]


def _shown(value: Any) -> str:
    """`repr(value)`, cut to SHOWN characters so that a huge bad value does not flood the message."""
    text = repr(value)
    return text if len(text) <= SHOWN else f'{text[:SHOWN]}...'


def _string(value: Any, source: str, path: str) -> str:
    if not isinstance(value, str) or not value:
        raise WorldError(f'{source}: {path}: expected a non-empty string, got {_shown(value)}')
    return value


def _number(value: Any, source: str, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise WorldError(f'{source}: {path}: expected a number, got {type(value).__name__} {_shown(value)}')
    try:
        number = float(value)
    except OverflowError:
        raise WorldError(f'{source}: {path}: the integer {_shown(value)} is too large for a number') from None
    if not math.isfinite(number):
        raise WorldError(f'{source}: {path}: must be finite, got {number}')
    return number


def _vector(value: Any, source: str, path: str) -> tuple[float, float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise WorldError(f'{source}: {path}: expected a list of 3 numbers, got {_shown(value)}')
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
