"""Benchmark of the whole-PR2 simulation: real-time factor headless, beside the floating gripper's on the same work.

Work: sweep every joint from the start (the locked drawer pushes back and stops), unlock the drawer
(key to the middle of its free range), sweep every joint again. The PR2's figure counts the time
spent in physics steps (what fake_pr2 runs); the one with the arm mover in the same process also
counts proprioception, planning and watching (which run in their own nodes in the graph).
"""

from __future__ import annotations

import time

from jointdep_core.kinematics import KinematicsError
from jointdep_core.world import load_world

from jointdep_sim.pr2_mover import Pr2Mover
from jointdep_sim.pr2_robot import Pr2World
from jointdep_sim.simulation import Simulation, WrenchSamples


def gripper_factor() -> float:
    """Simulated seconds per wall second of the floating gripper on the work."""
    world = load_world('pr2_cabinet')
    sim = Simulation(world)
    started = time.perf_counter()
    for name in world.names:
        sim.sweep(name)
    sim.move({'key': 1.445})
    for name in world.names:
        sim.sweep(name)
    factor = sim.time / (time.perf_counter() - started)
    sim.close()
    return factor


def pr2_factors() -> tuple[float, float, float]:
    """(physics-only factor, factor with the in-process arm mover, simulated seconds) of the whole PR2."""
    world = load_world('pr2_cabinet')
    sim = Pr2World(world)
    stepping = [0.0]
    step = sim.step

    def timed(n: int = 1) -> WrenchSamples:
        begin = time.perf_counter()
        try:
            return step(n)
        finally:
            stepping[0] += time.perf_counter() - begin

    sim.step = timed  # type: ignore[method-assign]
    mover = Pr2Mover(sim)

    def sweep(name: str) -> None:
        try:
            mover.sweep(name)
        except KinematicsError as exc:          # a pose out of the arm's reach: that motion is not made
            print(f'  {name}: {exc}')

    begin, started = sim.time, time.perf_counter()
    for name in world.names:
        sweep(name)
    mover.move({'key': 1.445})
    for name in world.names:
        sweep(name)
    wall = time.perf_counter() - started
    simulated = sim.time - begin
    sim.close()
    return simulated / stepping[0], simulated / wall, simulated


def main() -> None:
    """Print the figures."""
    started = time.perf_counter()
    Pr2World(load_world('pr2_cabinet')).close()
    print(f'build the whole PR2 at pr2_cabinet: {1e3 * (time.perf_counter() - started):.0f} ms')
    physics, whole, simulated = pr2_factors()
    print(f'real-time factor, whole PR2, physics (fake_pr2): {physics:5.1f} ({simulated:.1f} s simulated)')
    print(f'real-time factor, whole PR2 with the arm mover in-process: {whole:5.1f}')
    print(f'real-time factor, floating gripper, same work: {gripper_factor():5.1f}')


if __name__ == '__main__':
    main()
