"""Benchmark: CPU (user + system) of whole explorations, every node of the graph included.

`jointdep explore` reaps the nodes it starts, so the CPU of its run as this process's child covers the
whole graph. Two runs, as issue-style figures: the whole PR2 (`--robot pr2 --actions 8 --rate 5`) and
random_1 (`--actions 10 --rate 10`). Figures depend on the machine and its load: printed, never asserted.

    python tests/bench/bench_explore_cpu.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import random
import resource
import statistics
import subprocess
import tempfile
import time

RUNS = {
    'whole PR2, pr2_cabinet, 8 actions, rate 5': ['--world', 'pr2_cabinet', '--robot', 'pr2', '--actions', '8',
                                                  '--rate', '5'],
    'random_1, 10 actions, rate 10': ['--world', 'random_1', '--actions', '10', '--rate', '10'],
}


def cpu_of(args: list[str]) -> tuple[float, float]:
    """(CPU seconds, wall seconds) of one `jointdep explore` with `args`, in a domain of its own."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               ROS_DOMAIN_ID=str(random.SystemRandom().randint(1, 100)))
    with tempfile.TemporaryDirectory(prefix='bench_explore_cpu_') as run_dir:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        started = time.monotonic()
        subprocess.run(['jointdep', 'explore', *args, '--run-dir', run_dir], env=env, check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wall = time.monotonic() - started
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime, wall


def main() -> None:
    """Print the median CPU and wall time of each run over --repeat runs."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeat', type=int, default=3)
    args = parser.parse_args()
    for name, run in RUNS.items():
        figures = [cpu_of(run) for _ in range(args.repeat)]
        cpu = [c for c, _ in figures]
        print(f'{name}: CPU {statistics.median(cpu):.1f} s (runs {", ".join(f"{c:.1f}" for c in cpu)}), '
              f'wall {statistics.median(w for _, w in figures):.1f} s')


if __name__ == '__main__':
    main()
