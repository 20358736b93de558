"""Generated lockboxes in pybullet: every joint opens once its masters, recursively, stand in their windows."""

from __future__ import annotations

import pytest
from jointdep_core.lockbox import Layout, LockboxSpec, Topology, lockbox
from jointdep_core.world_types import World

from jointdep_sim.simulation import Simulation

SPECS = [LockboxSpec(3, 6, Topology.CHAIN, Layout.MISLEADING), LockboxSpec(4, 8, Topology.TREE, Layout.CLUSTER),
         LockboxSpec(5, 9, Topology.MIXED, Layout.ROW)]


def _open(sim: Simulation, world: World, joint: str, depth: int = 0) -> None:
    """Put every master of `joint` into its window (opening it first), until `joint` is free."""
    assert depth <= len(world.joints), f'{joint}: masters nested deeper than the joint count'
    for _ in range(len(world.joints)):
        held = [lock for lock in world.locks if lock.slave == joint
                and not lock.is_free(sim.configuration()[lock.master])]
        if not held:
            return
        lock = held[0]
        _open(sim, world, lock.master, depth + 1)
        (lower, upper), = lock.free_when
        result = sim.move({lock.master: 0.5 * (lower + upper)})
        assert result.reached, f'{lock.master} into the window of {joint}: {result.message}'
    raise AssertionError(f'{joint}: its masters never stood in their windows together')


@pytest.mark.parametrize('spec', SPECS, ids=lambda spec: spec.name)
def test_every_joint_of_a_generated_lockbox_moves_once_its_masters_are_in_their_windows(spec: LockboxSpec) -> None:
    world = lockbox(spec)
    with Simulation(world, seed=spec.seed) as sim:
        for joint in world.joints:
            _open(sim, world, joint.name)
            assert not sim.locked(joint.name)
            target = joint.upper if sim.configuration()[joint.name] < 0.5 * (joint.lower + joint.upper) else joint.lower
            result = sim.move({joint.name: target})
            assert result.reached, f'{joint.name} to {target}: {result.message}'


@pytest.mark.parametrize('spec', SPECS[:1], ids=lambda spec: spec.name)
def test_a_joint_behind_a_closed_master_does_not_move(spec: LockboxSpec) -> None:
    world = lockbox(spec)
    start = {joint.name: joint.lower for joint in world.joints}
    locked = next(name for name in world.names if world.is_locked(name, start))
    with Simulation(world, seed=spec.seed) as sim:
        joint = world.joint(locked)
        result = sim.move({locked: joint.upper})
        assert not result.reached and abs(result.configuration[locked] - joint.lower) < 0.02
