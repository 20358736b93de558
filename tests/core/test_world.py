"""World files: loading, validation errors naming file/key/problem, built-ins, random environments."""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from jointdep_core.world import (
    FeedbackRange, World, WorldError, builtin_names, load_world, parse_world, random_environment, world_to_dict,
    world_to_yaml,
)

TAB_II = ('cupboard_with_handle', 'cupboard_with_lock', 'drawer_with_handle', 'drawer_with_lock')
SEVERAL_MASTERS = ('lockbox_chain', 'lockbox_two_masters', 'safe')


def cabinet() -> dict[str, Any]:
    return copy.deepcopy(world_to_dict(load_world('pr2_cabinet')))


def write(tmp_path: Path, data: Any) -> Path:
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump(data), encoding='utf-8')
    return path


def test_pr2_cabinet_matches_the_architecture_example() -> None:
    world = load_world('pr2_cabinet')
    assert world.names == ('drawer', 'key')
    drawer, key = world.joints
    assert (drawer.type, drawer.lower, drawer.upper, drawer.position) == ('prismatic', 0.0, 0.35, (0.6, 0.0, 0.75))
    assert drawer.axis == (-1.0, 0.0, 0.0) and drawer.object == 'cabinet' and drawer.parent is None
    assert (key.parent, key.friction, key.feedback) == ('drawer', 0.05, (FeedbackRange(1.27, 1.62, 0.30),))
    assert world.truth() == {'drawer': frozenset({'key'}), 'key': None}
    assert world.truth_labels() == {'drawer': 'key', 'key': 'independent'}
    assert world.objects() == {'cabinet': ('drawer', 'key')}
    np.testing.assert_allclose(world.lower, [0.0, 0.0])
    np.testing.assert_allclose(world.upper, [0.35, 3.1416])


def test_locking_follows_the_free_ranges_including_their_ends() -> None:
    world = load_world('pr2_cabinet')
    assert world.is_locked('drawer', {'key': 0.0, 'drawer': 0.0})
    assert not world.is_locked('drawer', {'key': 1.27, 'drawer': 0.0})
    assert not world.is_locked('drawer', {'key': 1.62, 'drawer': 0.0})
    assert world.is_locked('drawer', {'key': 1.63, 'drawer': 0.0})
    assert not world.is_locked('key', {'key': 0.0, 'drawer': 0.0})


def test_friction_at_uses_the_feedback_ranges_vectorised() -> None:
    key = load_world('pr2_cabinet').joint('key')
    np.testing.assert_allclose(key.friction_at(np.array([0.0, 1.27, 1.5, 1.62, 2.0])), [0.05, 0.3, 0.3, 0.3, 0.05])
    assert key.friction_at(1.0) == 0.05


@pytest.mark.parametrize('name', ['pr2_cabinet', *TAB_II])
def test_every_builtin_loads_and_round_trips(name: str, tmp_path: Path) -> None:
    world = load_world(name)
    assert parse_world(world_to_dict(world), 'dict') == world
    path = tmp_path / f'{name}.yaml'
    path.write_text(world_to_yaml(world), encoding='utf-8')
    assert load_world(path) == world
    assert sum(master is not None for master in world.truth().values()) == 1
    for joint in world.joints:
        assert math.isclose(math.hypot(*joint.axis), 1.0)


def test_builtin_names_lists_the_paper_objects_and_the_several_master_worlds() -> None:
    assert set(builtin_names()) == {'pr2_cabinet', *TAB_II, *SEVERAL_MASTERS}


@pytest.mark.parametrize('name', SEVERAL_MASTERS)
def test_every_several_master_builtin_round_trips(name: str, tmp_path: Path) -> None:
    world = load_world(name)
    assert parse_world(world_to_dict(world), 'dict') == world
    path = tmp_path / f'{name}.yaml'
    path.write_text(world_to_yaml(world), encoding='utf-8')
    assert load_world(path) == world


def test_lockbox_chain_frees_each_bolt_only_behind_the_previous_one() -> None:
    world = load_world('lockbox_chain')
    assert world.truth_labels() == {'bolt0': 'independent', 'bolt1': 'bolt0', 'bolt2': 'bolt1', 'bolt3': 'bolt2',
                                    'bolt4': 'bolt3'}
    window = math.radians(170.0)
    for opened in range(5):
        config = {f'bolt{n}': window if n < opened else 0.0 for n in range(5)}
        assert [world.is_locked(f'bolt{n}', config) for n in range(5)] == [n > opened for n in range(5)]
    assert world.is_locked('bolt1', {'bolt0': math.radians(159.0)})
    for joint in world.joints:
        assert (joint.lower, joint.upper) == (0.0, 3.1416)
        assert joint.friction_at(math.radians(165.0)) != joint.friction_at(math.radians(155.0))
    assert math.dist(world.joint('bolt0').position, world.joint('bolt4').position) == pytest.approx(0.693, abs=1e-3)


def test_lockbox_two_masters_locks_a_bolt_also_behind_the_next_one() -> None:
    world = load_world('lockbox_two_masters')
    assert world.truth() == {'bolt0': frozenset({'bolt1'}), 'bolt1': frozenset({'bolt0', 'bolt2'}),
                             'bolt2': frozenset({'bolt1', 'bolt3'}), 'bolt3': frozenset({'bolt2', 'bolt4'}),
                             'bolt4': frozenset({'bolt3'})}
    assert world.truth_labels()['bolt2'] == 'bolt1+bolt3'
    up, down = math.radians(170.0), 0.0
    assert not world.is_locked('bolt0', {'bolt1': down})
    assert world.is_locked('bolt0', {'bolt1': up})
    assert not world.is_locked('bolt2', {'bolt1': up, 'bolt3': down})
    assert world.is_locked('bolt2', {'bolt1': up, 'bolt3': up})
    assert world.is_locked('bolt2', {'bolt1': down, 'bolt3': down})
    assert not world.is_locked('bolt4', {'bolt3': up})


def test_safe_door_needs_both_handle_and_dial() -> None:
    world = load_world('safe')
    assert world.truth_labels() == {'door': 'handle+dial', 'handle': 'independent', 'dial': 'independent'}
    handle, dial = math.radians(85.0), math.radians(130.0)
    assert not world.is_locked('door', {'handle': handle, 'dial': dial})
    assert world.is_locked('door', {'handle': 0.0, 'dial': dial})
    assert world.is_locked('door', {'handle': handle, 'dial': 0.0})
    for name in ('handle', 'dial'):
        (lock,) = [lock for lock in world.locks if lock.master == name]
        master = world.joint(name)
        low, high = lock.free_when[0]
        assert master.friction_at(low + 1e-3) != master.friction_at(low - 1e-2)


def test_master_of_every_tab_ii_object_gives_feedback_where_it_unlocks() -> None:
    for name in TAB_II:
        world = load_world(name)
        (lock,) = world.locks
        master = world.joint(lock.master)
        assert master.parent == lock.slave
        low, high = lock.free_when[0]
        assert master.friction_at(low) != master.friction_at(low - 0.01) or low == master.lower
        assert master.friction_at(high) != master.friction_at(high + 0.01) or high == master.upper


def test_fifty_random_environments_are_valid_with_three_pairs() -> None:
    for seed in range(50):
        world = random_environment(seed)
        assert world.name == f'random_{seed}'
        assert parse_world(world_to_dict(world), world.name) == world
        pairs = [(slave, master) for slave, master in world.truth().items() if master is not None]
        assert len(pairs) == 3 and len(world.objects()) == 3
        for lock in world.locks:
            master = world.joint(lock.master)
            ((low, high),) = lock.free_when
            if lock.master.startswith('key'):
                assert math.isclose(high - low, math.radians(20.0), abs_tol=2e-4)
                assert master.lower < low and high < master.upper
            else:
                assert math.radians(5.0) - 1e-4 <= high - low <= math.radians(10.0) + 1e-4
                assert low == master.lower or high == master.upper
        gaps = [math.dist(a.position, b.position) for a in world.joints for b in world.joints
                if a.object != b.object]
        assert min(gaps) >= 0.5


def test_random_environment_is_reproducible_and_varies_with_seed() -> None:
    assert random_environment(7) == random_environment(7)
    assert len({world_to_yaml(random_environment(seed)) for seed in range(5)}) == 5
    assert random_environment(1, objects=5).names[-2:] in (('door5', 'handle5'), ('door5', 'key5'),
                                                           ('drawer5', 'handle5'), ('drawer5', 'key5'))


def test_random_environment_rejects_no_objects() -> None:
    with pytest.raises(WorldError, match=r'random_2: objects: need a positive integer, got 0'):
        random_environment(2, objects=0)


def test_unknown_world_name_lists_the_builtins() -> None:
    with pytest.raises(WorldError, match=r'no_such: no such file and not a built-in world \(built-ins: .*pr2_cabinet'):
        load_world('no_such')


def test_invalid_yaml_is_reported_with_the_file(tmp_path: Path) -> None:
    path = tmp_path / 'broken.yaml'
    path.write_text('joints: [a, : b', encoding='utf-8')
    with pytest.raises(WorldError, match=r'broken\.yaml: not valid YAML'):
        load_world(path)


def test_unknown_joint_query_names_the_known_joints() -> None:
    with pytest.raises(WorldError, match=r'pr2_cabinet: joints\.door: unknown joint; known joints: drawer, key'):
        load_world('pr2_cabinet').joint('door')


def test_is_locked_needs_the_master_position() -> None:
    with pytest.raises(WorldError, match=r"lacks the position of 'key', the master of 'drawer'"):
        load_world('pr2_cabinet').is_locked('drawer', {'drawer': 0.0})


def _del(data: dict[str, Any], *keys: str) -> None:
    target = data
    for key in keys[:-1]:
        target = target[key]
    del target[keys[-1]]


def _set(data: dict[str, Any], value: Any, *keys: Any) -> None:
    target = data
    for key in keys[:-1]:
        target = target[key]
    target[keys[-1]] = value


BAD_CASES = [
    ('missing key', lambda d: _del(d, 'joints', 'key', 'lower'), r'joints\.key\.lower: missing required key'),
    ('missing name', lambda d: _del(d, 'name'), r'name: missing required key'),
    ('wrong type', lambda d: _set(d, 'abc', 'joints', 'key', 'lower'),
     r"joints\.key\.lower: expected a number, got str 'abc'"),
    ('bool as number', lambda d: _set(d, True, 'joints', 'key', 'upper'), r'joints\.key\.upper: expected a number'),
    ('joint type', lambda d: _set(d, 'ball', 'joints', 'key', 'type'),
     r"joints\.key\.type: 'ball' is not one of revolute, prismatic"),
    ('lower >= upper', lambda d: _set(d, 3.5, 'joints', 'key', 'lower'),
     r'joints\.key\.lower: lower 3\.5 must be below upper 3\.1416'),
    ('NaN', lambda d: _set(d, float('nan'), 'joints', 'drawer', 'upper'),
     r'joints\.drawer\.upper: must be finite, got nan'),
    ('infinite position', lambda d: _set(d, [0.6, float('inf'), 0.7], 'joints', 'drawer', 'position'),
     r'joints\.drawer\.position\[1\]: must be finite'),
    ('short position', lambda d: _set(d, [0.6, 0.0], 'joints', 'drawer', 'position'),
     r'joints\.drawer\.position: expected a list of 3 numbers'),
    ('zero axis', lambda d: _set(d, [0, 0, 0], 'joints', 'drawer', 'axis'), r'joints\.drawer\.axis: .*zero length'),
    ('negative friction', lambda d: _set(d, -1.0, 'joints', 'drawer', 'friction'),
     r'joints\.drawer\.friction: must be >= 0'),
    ('unknown key', lambda d: _set(d, 1.0, 'joints', 'drawer', 'frction'),
     r'joints\.drawer\.frction: unknown key; allowed keys: type'),
    ('unknown parent', lambda d: _set(d, 'door', 'joints', 'key', 'parent'),
     r"joints\.key\.parent: unknown joint 'door'; known joints: drawer, key"),
    ('parent cycle', lambda d: _set(d, 'key', 'joints', 'drawer', 'parent'),
     r'joints\.(drawer|key)\.parent: the parent chain forms a cycle'),
    ('coinciding joints', lambda d: _set(d, [0.6, 0.0, 0.75], 'joints', 'key', 'position'),
     r'joints\.key\.position: coincides with joints\.drawer\.position'),
    ('feedback outside range', lambda d: _set(d, [{'from': 3.0, 'to': 4.0, 'friction': 0.3}], 'joints', 'key',
                                              'feedback'),
     r'joints\.key\.feedback\[0\]: \[3\.0, 4\.0\] lies outside the joint range'),
    ('feedback reversed', lambda d: _set(d, [{'from': 2.0, 'to': 1.0, 'friction': 0.3}], 'joints', 'key',
                                         'feedback'),
     r'joints\.key\.feedback\[0\]: from 2\.0 must be below to 1\.0'),
    ('no joints', lambda d: _set(d, {}, 'joints'), r'joints: a world needs at least one joint'),
    ('joints not a mapping', lambda d: _set(d, [1, 2], 'joints'), r'joints: expected a mapping, got list'),
    ('locks not a list', lambda d: _set(d, {'a': 1}, 'locks'), r'locks: expected a list, got dict'),
    ('lock unknown master', lambda d: _set(d, 'handle', 'locks', 0, 'master'),
     r"locks\[0\]\.master: unknown joint 'handle'; known joints: drawer, key"),
    ('lock unknown slave', lambda d: _set(d, 'door', 'locks', 0, 'slave'), r"locks\[0\]\.slave: unknown joint 'door'"),
    ('joint locks itself', lambda d: _set(d, 'key', 'locks', 0, 'slave'),
     r"locks\[0\]: joint 'key' cannot lock itself"),
    ('free_when missing', lambda d: _del(d, 'locks', 0, 'free_when'), r'locks\[0\]\.free_when: missing required key'),
    ('free_when empty', lambda d: _set(d, [], 'locks', 0, 'free_when'),
     r'locks\[0\]\.free_when: expected a non-empty list'),
    ('free_when not a pair', lambda d: _set(d, [[1.0]], 'locks', 0, 'free_when'),
     r'locks\[0\]\.free_when\[0\]: expected \[lower, upper\]'),
    ('free_when reversed', lambda d: _set(d, [[1.5, 1.2]], 'locks', 0, 'free_when'),
     r'locks\[0\]\.free_when\[0\]: lower 1\.5 must be below upper 1\.2'),
    ('free_when out of range', lambda d: _set(d, [[3.0, 3.5]], 'locks', 0, 'free_when'),
     r"locks\[0\]\.free_when\[0\]: \[3\.0, 3\.5\] lies outside the range \[0\.0, 3\.1416\] of master 'key'"),
    ('free_when overlapping', lambda d: _set(d, [[1.0, 1.5], [1.4, 2.0]], 'locks', 0, 'free_when'),
     r'locks\[0\]\.free_when: ranges overlap at 1\.4'),
    ('free_when NaN', lambda d: _set(d, [[float('nan'), 1.5]], 'locks', 0, 'free_when'),
     r'locks\[0\]\.free_when\[0\]\[0\]: must be finite'),
    ('duplicate lock', lambda d: d['locks'].append(copy.deepcopy(d['locks'][0])),
     r"locks\[1\]: a second lock of 'drawer' by 'key'"),
]


@pytest.mark.parametrize(('case', 'edit', 'message'), BAD_CASES, ids=[case[0] for case in BAD_CASES])
def test_malformed_world_file_names_file_key_and_problem(case: str, edit: Any, message: str,
                                                         tmp_path: Path) -> None:
    data = cabinet()
    edit(data)
    path = write(tmp_path, data)
    with pytest.raises(WorldError, match=rf'^{re.escape(str(path))}: {message}'):
        load_world(path)


def test_top_level_must_be_a_mapping() -> None:
    with pytest.raises(WorldError, match=r'<dict>: <top>: expected a mapping, got list'):
        parse_world([1, 2])


def test_world_is_a_value() -> None:
    world = load_world('drawer_with_lock')
    assert isinstance(world, World) and hash(world.joints[0]) == hash(load_world('drawer_with_lock').joints[0])
