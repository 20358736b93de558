"""World bounds: sizes, limits, places and resistances within stated bounds, locks that never open, unreadable files."""

from __future__ import annotations

import copy
import math
import re
import shutil
import subprocess
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
import yaml

from jointdep_core.belief import Belief
from jointdep_core.world import Lock, World, WorldError, load_world, parse_world, random_environment, world_to_dict
from jointdep_core.world_io import MAX_DEPTH, MAX_FILE_BYTES
from jointdep_core.world_types import (
    MAX_COORDINATE, MAX_FEEDBACK_RANGES, MAX_FREE_RANGES, MAX_FRICTION, MAX_JOINTS, MAX_LOCKS, MAX_NAME_LENGTH,
    MAX_SPAN,
)


def cabinet() -> dict[str, Any]:
    return copy.deepcopy(world_to_dict(load_world('pr2_cabinet')))


def dial(name: str, z: float, **extra: Any) -> dict[str, Any]:
    """A revolute joint of range [0, 1] rad at height `z`."""
    return {'type': 'revolute', 'lower': 0.0, 'upper': 1.0, 'position': [0.5, 0.0, z], **extra}


def load_file(tmp_path: Path, data: Any) -> World:
    path = tmp_path / 'world.yaml'
    path.write_text(yaml.safe_dump(data), encoding='utf-8')
    return load_world(path)


def set_key(data: dict[str, Any], value: Any, *keys: Any) -> dict[str, Any]:
    target = data
    for key in keys[:-1]:
        target = target[key]
    target[keys[-1]] = value
    return data


OUT_OF_BOUNDS = [
    ('upper 1e308', (1e308, 'joints', 'drawer', 'upper'),
     r'joints\.drawer\.upper: 1e\+308 m is beyond the largest prismatic limit, \+-5 m'),
    ('upper 1000 m (200,000 bins)', (1000.0, 'joints', 'drawer', 'upper'),
     r'joints\.drawer\.upper: 1000 m is beyond the largest prismatic limit'),
    ('lower -1e308', (-1e308, 'joints', 'drawer', 'lower'), r'joints\.drawer\.lower: -1e\+308 m is beyond'),
    ('revolute 5 turns', (10 * math.pi, 'joints', 'key', 'upper'),
     r'joints\.key\.upper: 31\.4159 rad is beyond the largest revolute limit, \+-25\.1327 rad'),
    ('integer beyond float', (10 ** 400, 'joints', 'key', 'upper'),
     r'joints\.key\.upper: the integer 1000.*\.\.\. is too large for a number'),
    ('position 1e308', ([0.6, 1e308, 0.75], 'joints', 'drawer', 'position'),
     r'joints\.drawer\.position\[1\]: 1e\+308 m is beyond \+-100 m'),
    ('position 1 km', ([1000.0, 0.0, 0.75], 'joints', 'drawer', 'position'),
     r'joints\.drawer\.position\[0\]: 1000 m is beyond \+-100 m'),
    ('friction 1e308', (1e308, 'joints', 'drawer', 'friction'),
     r'joints\.drawer\.friction: 1e\+308 is above the largest resistance, 1000 N or N m'),
    ('feedback friction', ([{'from': 1.27, 'to': 1.62, 'friction': 5000.0}], 'joints', 'key', 'feedback'),
     r'joints\.key\.feedback\[0\]\.friction: 5000 is above the largest resistance'),
    ('grasp position', ({'joint': 'key', 'position': [0.6, 0.0, 1e9]}, 'grasp'),
     r'grasp\.position\[2\]: 1e\+09 m is beyond \+-100 m'),
]


@pytest.mark.parametrize(('case', 'edit', 'message'), OUT_OF_BOUNDS, ids=[case[0] for case in OUT_OF_BOUNDS])
def test_a_value_out_of_bounds_is_refused_naming_file_key_and_bound(case: str, edit: tuple[Any, ...], message: str,
                                                                    tmp_path: Path) -> None:
    data = set_key(cabinet(), *edit)
    with pytest.raises(WorldError, match=rf'^{re.escape(str(tmp_path / "world.yaml"))}: {message}'):
        load_file(tmp_path, data)


def test_a_range_longer_than_the_span_bound_is_refused_though_both_limits_are_within() -> None:
    data = set_key(set_key(cabinet(), -3.0, 'joints', 'drawer', 'lower'), 3.0, 'joints', 'drawer', 'upper')
    with pytest.raises(WorldError, match=r'cab: joints\.drawer: the range \[-3\.0, 3\.0\] spans 6 m, more than a '
                                         r'prismatic joint may \(5 m\)'):
        parse_world(data, 'cab')


def test_every_number_of_the_cabinet_set_to_1e308_is_refused() -> None:
    """No number of a world file (but a direction) may be astronomically large: none reaches the nodes."""
    paths: list[tuple[Any, ...]] = []
    for name, joint in cabinet()['joints'].items():
        paths += [('joints', name, key) for key in ('lower', 'upper', 'friction')]
        paths += [('joints', name, 'position', index) for index in range(3)]
        for number, _ in enumerate(joint.get('feedback', [])):
            paths += [('joints', name, 'feedback', number, key) for key in ('from', 'to', 'friction')]
    paths += [('locks', 0, 'free_when', 0, index) for index in range(2)]
    paths += [('grasp', 'position', index) for index in range(3)]
    for path in paths:
        with pytest.raises(WorldError, match=r'^cab: '):
            parse_world(set_key(cabinet(), 1e308, *path), 'cab')


def test_the_largest_allowed_joints_give_a_belief_of_1440_and_1000_bins() -> None:
    world = parse_world({'name': 'large', 'joints': {
        'dial': {'type': 'revolute', 'lower': -MAX_SPAN['revolute'] / 2, 'upper': MAX_SPAN['revolute'] / 2,
                 'position': [MAX_COORDINATE, -MAX_COORDINATE, 0.0], 'friction': MAX_FRICTION},
        'rail': {'type': 'prismatic', 'lower': 0.0, 'upper': MAX_SPAN['prismatic'], 'position': [0.0, 0.0, 0.0]}}})
    belief = Belief(world)
    assert (belief.segmentation('dial').bins, belief.segmentation('rail').bins) == (1440, 1000)


def test_sizes_beyond_the_bounds_are_refused() -> None:
    joints = {f'j{n}': dial(f'j{n}', 0.1 * n) for n in range(MAX_JOINTS + 1)}
    with pytest.raises(WorldError, match=rf'^many: joints: {MAX_JOINTS + 1} joints, at most {MAX_JOINTS} allowed'):
        parse_world({'name': 'many', 'joints': joints}, 'many')
    names = [f'j{n}' for n in range(17)]
    locks = [{'slave': a, 'master': b, 'free_when': [[0.0, 1.0]]} for a in names for b in names if a != b]
    assert len(locks) > MAX_LOCKS
    with pytest.raises(WorldError, match=rf'^many: locks: {len(locks)} locks, at most {MAX_LOCKS} allowed'):
        parse_world({'name': 'many', 'joints': {n: dial(n, 0.1 * i) for i, n in enumerate(names)},
                     'locks': locks}, 'many')
    bands = [{'from': 0.001 * n, 'to': 0.001 * n + 0.0005, 'friction': 1.0} for n in range(MAX_FEEDBACK_RANGES + 1)]
    with pytest.raises(WorldError, match=rf'^many: joints\.a\.feedback: {MAX_FEEDBACK_RANGES + 1} ranges, at most '
                                         rf'{MAX_FEEDBACK_RANGES} allowed'):
        parse_world({'name': 'many', 'joints': {'a': dial('a', 0.0, feedback=bands)}}, 'many')
    windows = [[0.01 * n, 0.01 * n + 0.005] for n in range(MAX_FREE_RANGES + 1)]
    with pytest.raises(WorldError, match=rf'^many: locks\[0\]\.free_when: {MAX_FREE_RANGES + 1} ranges, at most '
                                         rf'{MAX_FREE_RANGES} allowed'):
        parse_world({'name': 'many', 'joints': {'a': dial('a', 0.0), 'b': dial('b', 1.0)},
                     'locks': [{'slave': 'b', 'master': 'a', 'free_when': windows}]}, 'many')


@pytest.mark.parametrize(('name', 'message'), [
    ('independent', r"joints\.independent: a joint name may not be 'independent' nor contain '\+'"),
    ('a+b', r"joints\.a\+b: a joint name may not be 'independent'"),
    (' drawer', r"joints\. drawer: ' drawer' is not a name: need 1 to 64 printable characters"),
    ('x' * (MAX_NAME_LENGTH + 1), r"joints\.x+: 'x{64}\.\.\.' is not a name"),
    ('tab\there', r"joints\.tab\there: 'tab\\there' is not a name"),
])
def test_joint_names_the_beliefs_cannot_tell_apart_are_refused(name: str, message: str) -> None:
    with pytest.raises(WorldError, match=rf'^w: {message}'):
        parse_world({'name': 'w', 'joints': {name: dial(name, 0.0)}}, 'w')


def test_a_joint_name_yaml_reads_as_no_string_is_refused_with_the_fix(tmp_path: Path) -> None:
    path = tmp_path / 'yes.yaml'
    path.write_text('name: w\njoints:\n  yes: {type: revolute, lower: 0, upper: 1, position: [0, 0, 0]}\n',
                    encoding='utf-8')
    with pytest.raises(WorldError, match=r'yes\.yaml: joints: the joint name True is not a string \(YAML read it '
                                         r'as a bool\); write it in quotes'):
        load_world(path)


def test_a_key_written_twice_is_refused_instead_of_silently_dropping_a_joint(tmp_path: Path) -> None:
    path = tmp_path / 'twice.yaml'
    path.write_text('name: w\njoints:\n  a: {type: revolute, lower: 0, upper: 1, position: [0, 0, 0]}\n'
                    '  a: {type: revolute, lower: 0, upper: 1, position: [0, 0, 1]}\n', encoding='utf-8')
    with pytest.raises(WorldError, match=r"(?s)twice\.yaml: not valid YAML: .*found the key 'a' twice.*line 4"):
        load_world(path)


def test_a_binary_file_is_refused_naming_the_file_and_the_byte(tmp_path: Path) -> None:
    path = tmp_path / 'image.yaml'
    path.write_bytes(b'name: w\n' + bytes(range(256)))
    with pytest.raises(WorldError, match=r'image\.yaml: not a UTF-8 text file \(byte 0x80 at offset 136\)'):
        load_world(path)


def test_a_nul_character_is_refused_as_invalid_yaml(tmp_path: Path) -> None:
    path = tmp_path / 'nul.yaml'
    path.write_bytes(b'name: w\x00\n')
    with pytest.raises(WorldError, match=r'nul\.yaml: not valid YAML: unacceptable character #x0000'):
        load_world(path)


def test_a_file_nested_5000_deep_is_refused_before_python_runs_out_of_stack(tmp_path: Path) -> None:
    path = tmp_path / 'deep.yaml'
    path.write_text('name: w\njoints:\n  a: ' + '[' * 5000, encoding='utf-8')
    with pytest.raises(WorldError, match=rf'deep\.yaml: line 3: nested deeper than {MAX_DEPTH} levels'):
        load_world(path)


def test_a_file_above_the_size_bound_is_refused_unread(tmp_path: Path) -> None:
    path = tmp_path / 'big.yaml'
    path.write_text('# padding\n' * (MAX_FILE_BYTES // 10 + 1), encoding='utf-8')
    with pytest.raises(WorldError, match=rf'big\.yaml: larger than {MAX_FILE_BYTES} bytes'):
        load_world(path)


def test_an_empty_file_says_so(tmp_path: Path) -> None:
    path = tmp_path / 'empty.yaml'
    path.write_text('', encoding='utf-8')
    with pytest.raises(WorldError, match=r'empty\.yaml: empty; a world file is a YAML mapping'):
        load_world(path)


def mutual_cabinet(key_free_when: list[list[float]]) -> dict[str, Any]:
    """pr2_cabinet with a second lock: the key turns only while the drawer is in `key_free_when`."""
    data = cabinet()
    data['locks'].append({'slave': 'key', 'master': 'drawer', 'free_when': key_free_when})
    return data


def test_locks_holding_each_other_shut_forever_are_refused_naming_the_cycle(tmp_path: Path) -> None:
    with pytest.raises(WorldError, match=r'world\.yaml: locks: the cycle drawer <- key <- drawer can never open: '
                                         r'with every joint at its lower limit'):
        load_file(tmp_path, mutual_cabinet([[0.1, 0.35]]))


def test_a_longer_cycle_is_named_in_lock_order_and_a_joint_behind_it_is_not_part_of_it() -> None:
    joints = {name: dial(name, 0.1 * n) for n, name in enumerate(('a', 'b', 'c', 'd'))}
    shut = [[0.5, 1.0]]   # every master rests at 0: each lock holds
    locks = [{'slave': 'd', 'master': 'a', 'free_when': shut}, {'slave': 'a', 'master': 'b', 'free_when': shut},
             {'slave': 'b', 'master': 'c', 'free_when': shut}, {'slave': 'c', 'master': 'a', 'free_when': shut}]
    with pytest.raises(WorldError, match=r'^w: locks: the cycle a <- b <- c <- a can never open'):
        parse_world({'name': 'w', 'joints': joints, 'locks': locks}, 'w')


def test_mutual_locks_that_can_open_stay_valid() -> None:
    """A key that turns only while the drawer is shut, a drawer that opens only with the key turned: real furniture."""
    world = parse_world(mutual_cabinet([[0.0, 0.01]]))
    assert world.truth_labels() == {'drawer': 'key', 'key': 'drawer'}
    assert not world.is_locked('key', {'drawer': 0.0}) and world.is_locked('key', {'drawer': 0.2})
    two = load_world('lockbox_two_masters')
    assert two.truth_labels()['bolt0'] == 'bolt1' and 'bolt0' in two.truth_labels()['bolt1']


def test_generated_worlds_pass_the_same_rules_as_files() -> None:
    """World() itself refuses a never-opening cycle and out-of-bound values, named by the world's name."""
    world = load_world('pr2_cabinet')
    back = Lock('key', 'drawer', ((0.1, 0.35),))
    with pytest.raises(WorldError, match=r'^pr2_cabinet: locks: the cycle drawer <- key <- drawer can never open'):
        World(world.name, world.joints, (*world.locks, back), world.grasp)
    far = replace(world.joints[0], upper=1e308)
    with pytest.raises(WorldError, match=r'^gen: joints\.drawer\.upper: 1e\+308 m is beyond'):
        World('gen', (far, world.joints[1]), world.locks)
    with pytest.raises(WorldError, match=r"^gen: locks\[0\]\.master: unknown joint 'key'"):
        World('gen', world.joints[:1], world.locks)
    with pytest.raises(WorldError, match=r'^gen: joints\.drawer: a second joint of that name'):
        World('gen', (world.joints[0], world.joints[0]), ())


def test_random_environments_of_up_to_the_joint_bound_are_valid_and_beyond_it_refused() -> None:
    assert len(random_environment(3, objects=MAX_JOINTS // 2).joints) == MAX_JOINTS
    with pytest.raises(WorldError, match=rf'^random_3: joints: {MAX_JOINTS + 2} joints, at most {MAX_JOINTS}'):
        random_environment(3, objects=MAX_JOINTS // 2 + 1)


def test_world_show_refuses_each_malformed_world_of_the_fault_probe_in_one_line(tmp_path: Path) -> None:
    """`jointdep world show FILE` as a user runs it: exit status 1 and one line naming the file, no traceback."""
    command = shutil.which('jointdep')
    assert command, 'the jointdep command is not on PATH (source install/setup.bash)'
    files = {'far.yaml': yaml.safe_dump(set_key(cabinet(), 1e308, 'joints', 'drawer', 'upper')).encode(),
             'long.yaml': yaml.safe_dump(set_key(cabinet(), 1000, 'joints', 'drawer', 'upper')).encode(),
             'cycle.yaml': yaml.safe_dump(mutual_cabinet([[0.1, 0.35]])).encode(),
             'binary.yaml': bytes(range(256)) * 4, 'deep.yaml': b'[' * 5000}
    for name, content in files.items():
        path = tmp_path / name
        path.write_bytes(content)
        result = subprocess.run([command, 'world', 'show', str(path)], capture_output=True, text=True, timeout=60,
                                check=False)
        assert (result.returncode, result.stdout) == (1, ''), (name, result)
        assert re.fullmatch(rf'jointdep world: {re.escape(str(path))}: [^\n]+\n', result.stderr), (name, result.stderr)
