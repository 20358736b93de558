"""Each Tab. II object and pr2_cabinet: the slave moves exactly when its master is in a free range."""

from __future__ import annotations

import math

import pytest
from jointdep_core.world import World, load_world

from jointdep_sim.simulation import Simulation

WORLDS = ('pr2_cabinet', 'cupboard_with_handle', 'cupboard_with_lock', 'drawer_with_handle', 'drawer_with_lock')
STILL = {'prismatic': 1e-3, 'revolute': math.radians(0.5)}   # "stays put"


def _outside(world: World, master: str, windows: tuple[tuple[float, float], ...]) -> float:
    """Middle of the widest part of the master's range that is in no free window."""
    joint = world.joint(master)
    ends = sorted([joint.lower, joint.upper] + [end for window in windows for end in window])
    gaps = [(b - a, (a + b) / 2.0) for a, b in zip(ends, ends[1:], strict=False)
            if not any(lo <= (a + b) / 2.0 <= hi for lo, hi in windows)]
    return max(gaps)[1]


@pytest.mark.parametrize('name', WORLDS)
def test_slave_moves_exactly_when_its_master_is_free(name: str) -> None:
    world = load_world(name)
    (lock,) = world.locks
    slave = world.joint(lock.slave)
    still = STILL[slave.type]
    free = sum(lock.free_when[0]) / 2.0
    blocked = _outside(world, lock.master, lock.free_when)
    opened = slave.lower + 0.6 * (slave.upper - slave.lower)
    with Simulation(world, seed=1) as sim:
        assert sim.move({lock.master: blocked}).reached
        assert sim.locked(lock.slave)
        pushed = sim.move({lock.slave: opened})
        assert not pushed.reached
        assert abs(pushed.configuration[lock.slave] - slave.lower) <= still

        assert sim.move({lock.master: free}).reached
        assert not sim.locked(lock.slave)
        moved = sim.move({lock.slave: opened})
        assert moved.reached, moved.message
        assert moved.configuration[lock.slave] == pytest.approx(opened, abs=still)

        assert sim.move({lock.master: blocked}).reached
        assert sim.locked(lock.slave)
        closing = sim.move({lock.slave: slave.lower})
        assert not closing.reached
        assert lock.slave in closing.message
        assert abs(closing.configuration[lock.slave] - opened) <= still

        assert sim.move({lock.master: free}).reached
        assert sim.move({lock.slave: slave.lower}).reached


def test_a_master_is_never_locked_by_its_slave() -> None:
    with Simulation(load_world('drawer_with_lock')) as sim:
        assert not sim.locked('key')
        result = sim.move({'key': 3.0})
        assert result.reached
        assert result.configuration['key'] == pytest.approx(3.0, abs=STILL['revolute'])
