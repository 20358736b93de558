"""The optional grasp entry of a world file: defaults, an orthonormal gripper frame, errors naming the key."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest

from jointdep_core.world import WorldError, load_world, parse_world, world_to_dict


def cabinet() -> dict[str, Any]:
    return copy.deepcopy(world_to_dict(load_world('pr2_cabinet')))


def test_pr2_cabinet_is_held_at_the_key_pointing_into_the_lock() -> None:
    grasp = load_world('pr2_cabinet').grasp
    assert grasp is not None
    assert grasp.joint == 'key'
    np.testing.assert_allclose(grasp.position, (0.62, 0.0, 0.80))
    np.testing.assert_allclose(grasp.approach, (1.0, 0.0, 0.0))
    np.testing.assert_allclose(grasp.up, (0.0, 0.0, 1.0))


def test_grasp_defaults_to_the_joint_place_against_its_axis_and_round_trips() -> None:
    data = cabinet()
    data['grasp'] = {'joint': 'drawer', 'up': [0.3, 0.0, 2.0]}
    world = parse_world(data)
    grasp = world.grasp
    assert grasp is not None
    np.testing.assert_allclose(grasp.position, world.joint('drawer').position)
    np.testing.assert_allclose(grasp.approach, (1.0, 0.0, 0.0))
    np.testing.assert_allclose(grasp.up, (0.0, 0.0, 1.0), atol=1e-12)   # made orthogonal to the approach
    assert parse_world(world_to_dict(world)) == world


def test_worlds_without_a_grasp_have_none() -> None:
    assert load_world('drawer_with_lock').grasp is None
    data = cabinet()
    del data['grasp']
    assert parse_world(data).grasp is None
    assert 'grasp' not in world_to_dict(parse_world(data))


@pytest.mark.parametrize(('grasp', 'message'), [
    ({'joint': 'lid'}, r"cab: grasp\.joint: unknown joint 'lid'; known joints: drawer, key"),
    ({'position': [0, 0, 0]}, r'cab: grasp\.joint: missing required key'),
    ({'joint': 'key', 'hold': 1}, r'cab: grasp\.hold: unknown key; allowed keys: joint, position, approach, up'),
    ({'joint': 'key', 'position': [0, 0]}, r'cab: grasp\.position: expected a list of 3 numbers'),
    ({'joint': 'key', 'approach': [0, 0, 0]}, r'cab: grasp\.approach: the direction \[0\.0, 0\.0, 0\.0\] has zero'),
    ({'joint': 'key', 'approach': [0, 0, 1]}, r'cab: grasp\.up: \[0\.0, 0\.0, 1\.0\] is parallel to the approach'),
    ({'joint': 'key', 'up': [0, 'x', 1]}, r'cab: grasp\.up\[1\]: expected a number'),
    ('key', r'cab: grasp: expected a mapping, got str'),
])
def test_bad_grasp_entries_name_the_key_and_the_problem(grasp: Any, message: str) -> None:
    data = cabinet()
    data['grasp'] = grasp
    with pytest.raises(WorldError, match=message):
        parse_world(data, 'cab')
