"""Random lockboxes: seeded, named like random_SEED, acyclic, laid out as asked, with detents at every window."""

from __future__ import annotations

import itertools

import numpy as np
import yaml
import pytest
from jointdep_core.lockbox import JOINTS_RANGE, Layout, LockboxSpec, Topology, lockbox, parse_lockbox_name
from jointdep_core.world import WorldError, resolve_world, world_to_yaml
from jointdep_core.world_io import parse_world

SPECS = [LockboxSpec(seed, joints, topology, layout)
         for seed, joints, (topology, layout) in zip(range(24), itertools.cycle((4, 7, 10, 12)),
                                                      itertools.cycle(itertools.product(Topology, Layout)))]


def _nearest(world) -> dict[str, str]:
    points = np.array([joint.position for joint in world.joints])
    distance = np.linalg.norm(points[:, None] - points[None], axis=2) + np.eye(len(points)) * 1e9
    return {name: world.names[int(distance[row].argmin())] for row, name in enumerate(world.names)}


@pytest.mark.parametrize('spec', SPECS, ids=lambda spec: spec.name)
def test_a_lockbox_is_the_same_for_the_same_name_and_survives_its_own_yaml(spec: LockboxSpec) -> None:
    world = lockbox(spec)
    assert world == resolve_world(spec.name) and world.name == spec.name
    assert parse_lockbox_name(spec.name) == spec
    assert len(world.joints) == spec.joints
    assert parse_world(yaml.safe_load(world_to_yaml(world)), world.name) == world


@pytest.mark.parametrize('spec', SPECS, ids=lambda spec: spec.name)
def test_every_lock_window_is_a_detent_of_its_master_and_no_joint_is_its_own_master(spec: LockboxSpec) -> None:
    world = lockbox(spec)
    for lock in world.locks:
        (window,) = lock.free_when
        assert (window[0], window[1]) in {(band.lower, band.upper) for band in world.joint(lock.master).feedback}
        assert world.joint(lock.master).friction_at(0.5 * sum(window)) > world.joint(lock.master).friction
    truth = world.truth()
    for joint in world.names:              # follow masters upwards: never back to the joint
        seen, frontier = set(), set(truth[joint] or ())
        while frontier:
            assert joint not in frontier
            seen |= frontier
            frontier = {m for f in frontier for m in (truth[f] or ())} - seen


def test_a_chain_is_one_root_then_one_slave_each_all_locked_at_the_start() -> None:
    world = lockbox(LockboxSpec(5, 10, Topology.CHAIN, Layout.ROW))
    truth = world.truth()
    assert sum(masters is None for masters in truth.values()) == 1
    assert all(masters is None or len(masters) == 1 for masters in truth.values())
    start = {joint.name: joint.lower for joint in world.joints}
    assert sum(not world.is_locked(name, start) for name in world.names) == 1


def test_a_chain_in_a_row_has_each_master_next_to_its_slave_and_a_misleading_one_never() -> None:
    for seed in range(6):
        row = lockbox(LockboxSpec(seed, 10, Topology.CHAIN, Layout.ROW))
        nearest = _nearest(row)
        assert all(nearest[lock.slave] in (lock.master,) + tuple(
            other.slave for other in row.locks if other.master == lock.slave) for lock in row.locks)
        misleading = lockbox(LockboxSpec(seed, 10, Topology.CHAIN, Layout.MISLEADING))
        nearest = _nearest(misleading)
        assert all(nearest[lock.slave] != lock.master for lock in misleading.locks)


def test_mixed_lockboxes_hold_and_locks_branches_and_both_joint_types() -> None:
    worlds = [lockbox(LockboxSpec(seed, 10)) for seed in range(12)]
    truths = [world.truth() for world in worlds]
    assert any(len(masters) == 2 for truth in truths for masters in truth.values() if masters)
    assert any(sum(lock.master == name for lock in world.locks) >= 2 for world in worlds for name in world.names)
    assert {joint.type for world in worlds for joint in world.joints} == {'revolute', 'prismatic'}


def test_a_lockbox_without_a_joint_count_draws_one_in_the_range() -> None:
    counts = {len(lockbox(LockboxSpec(seed)).joints) for seed in range(30)}
    assert min(counts) >= JOINTS_RANGE[0] and max(counts) <= JOINTS_RANGE[1] and len(counts) > 3


@pytest.mark.parametrize(('name', 'message'), [
    ('lockbox_1_3', r'joints: need an integer from 4 to 12, got 3'),
    ('lockbox_1_13', r'joints: need an integer from 4 to 12, got 13'),
    ('lockbox_1_6_ring_row', r'topology must be one of chain, tree, mixed and layout one of row'),
])
def test_a_lockbox_name_out_of_range_is_refused_naming_it(name: str, message: str) -> None:
    with pytest.raises(WorldError, match=message):
        resolve_world(name)


def test_a_topology_needs_a_joint_count() -> None:
    with pytest.raises(WorldError, match=r'lockbox_2: a topology or layout other than mixed needs a joint count'):
        LockboxSpec(2, None, Topology.CHAIN)


def test_names_that_are_no_lockbox_are_left_to_the_loader() -> None:
    assert parse_lockbox_name('lockbox_chain') is None
    assert resolve_world('lockbox_chain').name == 'lockbox_chain'
