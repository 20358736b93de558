"""Run every (environment, configuration) episode in parallel processes, resumably, and summarise them."""

from __future__ import annotations

import gc
import json
import multiprocessing
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any, TextIO

from jointdep_core.allocator import keep_freed_memory
from jointdep_core.belief import DEFAULT_MAX_MASTERS
from jointdep_sim.experiment.cluster import RayExecutor, ray_executor
from jointdep_sim.experiment.configuration import Configuration
from jointdep_sim.experiment.environments import Environments, RandomEnvironments
from jointdep_sim.experiment.episode import Episode, episode_lines, run_episode
from jointdep_sim.experiment.errors import ExperimentError
from jointdep_sim.experiment.figure import plot_fig5
from jointdep_sim.experiment.progress import Progress
from jointdep_sim.experiment.store import RunStore
from jointdep_sim.experiment.summary import summarise

__all__ = ['EpisodeFunction', 'RunResult', 'run_experiment']


@dataclass(frozen=True)
class RunResult:
    """What a run produced: the summary (as written to summary.json), wall time and worker time per phase."""

    summary: dict[str, Any]
    wall_seconds: float
    new_episodes: int
    seconds: dict[str, float]


EpisodeFunction = Callable[..., Episode]
RANDOM_ENVIRONMENTS = RandomEnvironments()


def run_experiment(*, out: Path, envs: Sequence[int], configurations: Sequence[Configuration], seed: int,
                   actions: int, jobs: int, progress: TextIO | None = None, figure: bool = True,
                   environments: Environments = RANDOM_ENVIRONMENTS, runner: str = 'batch',
                   max_masters: int = DEFAULT_MAX_MASTERS, episode: EpisodeFunction = run_episode,
                   cluster: str | None = None) -> RunResult:
    """Run the missing episodes of `envs` x `configurations` into `out`, then write summary.json and fig5.png.

    `envs` are the episode indices: the seeds of random environments or lockboxes, or with one world
    (each its own simulation seed). `episode(env, configuration, seed=, actions=, world=)` runs one episode:
    `run_episode` in-process, or the node graph's runner (`runner` names it in run.json). Finished
    episodes already in `out` (same settings) are kept and not rerun; an episode's lines do not depend
    on scheduling, jobs or resumption. `cluster` (a Ray address, or `local`) runs the episodes as Ray tasks,
    `jobs` of them in flight (and `local` starts Ray with `jobs` CPUs); without it, `jobs` worker processes.
    """
    if actions < 1:
        raise ExperimentError(f'actions: need at least 1, got {actions}')
    if not envs:
        raise ExperimentError('envs: need at least one environment')
    if jobs < 1:
        raise ExperimentError(f'jobs: need at least 1, got {jobs}')
    started = time.monotonic()
    store = RunStore(out, seed=seed, actions=actions, world=environments.label, runner=runner,
                     max_masters=max_masters)
    todo = [(env, c) for env in envs for c in configurations if not store.finished(env, c)]
    bar = Progress(len(todo), stream=progress)
    try:
        if todo:
            with _executor(jobs, cluster) as pool:
                bar.detail = pool.describe if isinstance(pool, RayExecutor) else None
                _schedule(pool, jobs, todo, store, partial(_in_world, episode, environments, seed=seed,
                                                           actions=actions, max_masters=max_masters), bar)
    finally:
        bar.close()
        store.rewrite()
    summary = summarise(store.all_lines(), envs=envs, actions=actions,
                        labels=[c.label for c in configurations])
    summary['world'] = environments.label
    summary['runner'] = runner
    summary['max_masters'] = max_masters
    (out / 'summary.json').write_text(json.dumps(summary, indent=1) + '\n', encoding='utf-8')
    if figure:
        plot_fig5(summary, out / 'fig5.png')
    return RunResult(summary, time.monotonic() - started, bar.total, _phase_seconds(store.timings()))


def _schedule(pool: Executor, jobs: int, todo: Sequence[tuple[int, Configuration]], store: RunStore,
              episode: Callable[[int, Configuration], Episode], bar: Progress) -> None:
    """Keep `jobs` episodes in flight, in environment order."""
    waiting = list(todo)
    running: set[Future[Episode]] = set()
    while waiting or running:
        while len(running) < jobs and waiting:
            running.add(pool.submit(episode, *waiting.pop(0)))
        done, running = wait(running, return_when=FIRST_COMPLETED)
        for future in done:
            result = future.result()
            store.add(episode_lines(result), result.timing())
            bar.advance()


def _in_world(episode: EpisodeFunction, environments: Environments, env: int, configuration: Configuration,
              **settings: Any) -> Episode:
    """Episode `env` in its world (built in the worker: a world is made from its seed, not shipped)."""
    return episode(env, configuration, world=environments.world(env), **settings)


class _InProcess(Executor):
    """`--jobs 1`: run tasks in this process, so profilers and debuggers see them."""

    def submit(self, fn: Any, /, *args: Any, **kwargs: Any) -> Future[Any]:
        future: Future[Any] = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:    # handed to the caller through future.result()
            future.set_exception(exc)
        return future


@contextmanager
def _executor(jobs: int, cluster: str | None = None) -> Iterator[Executor]:
    """Ray tasks on `cluster`, else worker processes, forked: spawning would re-run the `jointdep` script.

    The parent holds no physics client, so nothing pybullet owns is duplicated. The allocator setting
    of `keep_freed_memory` is made here, so the workers inherit it (a Ray task makes it itself). What
    the parent holds is frozen for the garbage collector while workers fork: a worker must never
    finalize an inherited object whose owner thread did not come along (a ROS node of the calling
    program; one such finalizer crashed a worker inside a collection).
    """
    if cluster is not None:
        with ray_executor(cluster, cpus=jobs) as pool:
            yield pool
        return
    keep_freed_memory()
    if jobs == 1:
        yield _InProcess()
        return
    gc.freeze()
    try:
        with ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context('fork')) as pool:
            yield pool
    finally:
        gc.unfreeze()


def _phase_seconds(timings: Sequence[Mapping[str, Any]]) -> dict[str, float]:
    """Worker seconds per phase summed over every timing line of the run directory."""
    totals: dict[str, float] = {}
    for timing in timings:
        for phase, value in timing.get('seconds', {}).items():
            totals[phase] = totals.get(phase, 0.0) + float(value)
    return totals
