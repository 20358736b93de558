"""The several-master worlds in pybullet: lockbox bolts and the safe's door move exactly when every lock is free."""

from __future__ import annotations

import math

import pytest
from jointdep_core.world import load_world

from jointdep_sim.simulation import Simulation

UP = math.radians(170.0)
STILL = math.radians(0.5)


def test_lockbox_chain_opens_bolt_after_bolt_and_blocks_a_bolt_behind_a_closed_one() -> None:
    world = load_world('lockbox_chain')
    with Simulation(world, seed=1) as sim:
        blocked = sim.move({'bolt2': UP})
        assert not blocked.reached and abs(blocked.configuration['bolt2']) <= STILL
        for number in range(5):
            moved = sim.move({f'bolt{number}': UP})
            assert moved.reached, moved.message
            assert moved.configuration[f'bolt{number}'] == pytest.approx(UP, abs=STILL)
            assert [sim.locked(f'bolt{n}') for n in range(5)] == [n > number + 1 for n in range(5)]
        assert sim.move({'bolt2': 1.0}).reached
        assert sim.locked('bolt3') and not sim.locked('bolt4')
        stuck = sim.move({'bolt3': 0.5})
        assert not stuck.reached and stuck.configuration['bolt3'] == pytest.approx(UP, abs=STILL)


def test_lockbox_two_masters_locks_a_bolt_behind_the_next_one_too() -> None:
    world = load_world('lockbox_two_masters')
    with Simulation(world, seed=1) as sim:
        assert sim.move({'bolt0': UP}).reached
        assert sim.move({'bolt1': UP}).reached
        assert sim.locked('bolt0')                             # bolt1 in 160-180 holds bolt0
        back = sim.move({'bolt0': 0.0})
        assert not back.reached and back.configuration['bolt0'] == pytest.approx(UP, abs=STILL)
        assert sim.move({'bolt2': UP}).reached
        assert sim.locked('bolt1') and not sim.locked('bolt3')
        held = sim.move({'bolt1': 0.0})
        assert not held.reached and held.configuration['bolt1'] == pytest.approx(UP, abs=STILL)
        assert sim.move({'bolt2': 1.0}).reached
        assert sim.move({'bolt1': 0.0}).reached                # both masters of bolt1 free it again
        assert not sim.locked('bolt0')


@pytest.mark.parametrize(('handle', 'dial', 'opens'), [
    (math.radians(85.0), math.radians(130.0), True),
    (0.0, math.radians(130.0), False),
    (math.radians(85.0), math.radians(60.0), False),
])
def test_safe_door_opens_only_with_handle_down_and_dial_in_its_window(handle: float, dial: float,
                                                                      opens: bool) -> None:
    world = load_world('safe')
    with Simulation(world, seed=2) as sim:
        assert sim.move({'handle': handle, 'dial': dial}).reached
        assert sim.locked('door') is not opens
        result = sim.move({'door': 1.0})
        assert result.reached is opens
        assert result.configuration['door'] == pytest.approx(1.0 if opens else 0.0, abs=1e-2)
