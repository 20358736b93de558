"""Benchmark of the headless simulation: real-time factor while driving joints, and the wall time of sweeps."""

from __future__ import annotations

import time

from jointdep_core.world import World, load_world, random_environment

from jointdep_sim.simulation import Simulation


def _unlock_all(sim: Simulation, world: World) -> None:
    """Put every master in the middle of its first free window."""
    sim.move({lock.master: sum(lock.free_when[0]) / 2.0 for lock in world.locks})


def real_time_factor(world: World, *, seed: int = 0) -> tuple[float, float, float]:
    """Simulated seconds per wall second over a workload of moves and sweeps: (factor, sim s, wall s)."""
    sim = Simulation(world, seed=seed)
    started = time.perf_counter()
    for name in world.names:          # some slaves are locked here: they push, stall and fail
        sim.sweep(name)
    _unlock_all(sim, world)
    for name in world.names:          # now everything moves over its full range
        sim.sweep(name)
    wall = time.perf_counter() - started
    simulated = sim.time
    sim.close()
    return simulated / wall, simulated, wall


def sweep_every_joint(world: World, *, unlocked: bool, seed: int = 0) -> tuple[float, float]:
    """Wall and simulated seconds of one full sweep of every joint (after unlocking, if asked)."""
    sim = Simulation(world, seed=seed)
    if unlocked:
        _unlock_all(sim, world)
    begin, started = sim.time, time.perf_counter()
    for name in world.names:
        sim.sweep(name)
    wall = time.perf_counter() - started
    simulated = sim.time - begin
    sim.close()
    return wall, simulated


def main() -> None:
    """Print the figures."""
    started = time.perf_counter()
    Simulation(load_world('pr2_cabinet')).close()
    print(f'build pr2_cabinet: {1e3 * (time.perf_counter() - started):.1f} ms')
    for world in (load_world('pr2_cabinet'), random_environment(0), random_environment(1)):
        factor, simulated, wall = real_time_factor(world)
        print(f'real-time factor {world.name:12s} ({len(world.names)} joints): {factor:5.1f} '
              f'({simulated:.1f} s simulated in {wall:.2f} s)')
    for seed in (0, 1):
        world = random_environment(seed)
        for unlocked in (False, True):
            wall, simulated = sweep_every_joint(world, unlocked=unlocked)
            label = 'masters unlocked first' if unlocked else 'from the start (locked slaves stall)'
            print(f'full sweep of every joint of {world.name}, {label}: {wall:.2f} s wall '
                  f'({simulated:.1f} s simulated)')
    sim = Simulation(random_environment(0))
    started = time.perf_counter()
    sim.step(100_000)
    print(f'idle stepping: {100.0 / (time.perf_counter() - started):.0f} x real time')
    sim.close()


if __name__ == '__main__':
    main()
