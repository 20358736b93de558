"""Run every (environment, configuration) episode in parallel processes, resumably, and summarise them."""

from __future__ import annotations

import json
import multiprocessing
import time
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from jointdep_sim.experiment.configuration import Configuration
from jointdep_sim.experiment.episode import EnvironmentSweep, episode_lines, run_episode, sweep_environment
from jointdep_sim.experiment.errors import ExperimentError
from jointdep_sim.experiment.figure import plot_fig5
from jointdep_sim.experiment.progress import Progress
from jointdep_sim.experiment.store import RunStore
from jointdep_sim.experiment.summary import summarise

__all__ = ['RunResult', 'run_experiment']


@dataclass(frozen=True)
class RunResult:
    """What a run produced: the summary (as written to summary.json), wall time and worker time per phase."""

    summary: dict[str, Any]
    wall_seconds: float
    new_episodes: int
    seconds: dict[str, float]


def run_experiment(*, out: Path, envs: Sequence[int], configurations: Sequence[Configuration], seed: int,
                   actions: int, jobs: int, progress: TextIO | None = None, figure: bool = True) -> RunResult:
    """Run the missing episodes of `envs` x `configurations` into `out`, then write summary.json and fig5.png.

    Finished episodes already in `out` (same seed and action count) are kept and not rerun. Each
    environment's initial sweep runs once and is shared by its configurations; it depends only on
    (seed, environment), so an episode's lines do not depend on scheduling, jobs or resumption.
    """
    if actions < 1:
        raise ExperimentError(f'actions: need at least 1, got {actions}')
    if not envs:
        raise ExperimentError('envs: need at least one environment')
    if jobs < 1:
        raise ExperimentError(f'jobs: need at least 1, got {jobs}')
    started = time.monotonic()
    store = RunStore(out, seed=seed, actions=actions)
    todo = {env: [c for c in configurations if not store.finished(env, c)] for env in envs}
    todo = {env: missing for env, missing in todo.items() if missing}
    bar = Progress(sum(len(missing) for missing in todo.values()), stream=progress)
    try:
        if todo:
            with _executor(jobs) as pool:
                _schedule(pool, jobs, todo, store, seed=seed, actions=actions, bar=bar)
    finally:
        bar.close()
        store.rewrite()
    summary = summarise(store.all_lines(), envs=envs, actions=actions,
                        labels=[c.label for c in configurations])
    (out / 'summary.json').write_text(json.dumps(summary, indent=1) + '\n', encoding='utf-8')
    if figure:
        plot_fig5(summary, out / 'fig5.png')
    return RunResult(summary, time.monotonic() - started, bar.total, _phase_seconds(store.timings()))


def _schedule(pool: Executor, jobs: int, todo: Mapping[int, Sequence[Configuration]], store: RunStore, *,
              seed: int, actions: int, bar: Progress) -> None:
    """Keep `jobs` tasks in flight, episodes of swept environments first, sweeps in environment order."""
    unswept = list(todo)
    ready: list[tuple[int, Configuration, EnvironmentSweep]] = []
    running: dict[Future[Any], str] = {}
    while unswept or ready or running:
        while len(running) < jobs and (ready or unswept):
            if ready:
                env, configuration, sweep = ready.pop(0)
                running[pool.submit(run_episode, env, configuration, seed=seed, actions=actions,
                                    sweep=sweep)] = 'episode'
            else:
                running[pool.submit(sweep_environment, unswept.pop(0), seed=seed)] = 'sweep'
        done, _ = wait(running, return_when=FIRST_COMPLETED)
        for future in done:
            kind = running.pop(future)
            result = future.result()
            if kind == 'sweep':
                store.add_timing(result.timing())
                ready += [(result.env, configuration, result) for configuration in todo[result.env]]
            else:
                store.add(episode_lines(result), result.timing())
                bar.advance()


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
def _executor(jobs: int) -> Iterator[Executor]:
    """Worker processes, forked: spawning would re-run the `jointdep` script, which has no main guard.

    The parent holds no physics client, so nothing pybullet owns is duplicated.
    """
    if jobs == 1:
        yield _InProcess()
        return
    with ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context('fork')) as pool:
        yield pool


def _phase_seconds(timings: Sequence[Mapping[str, Any]]) -> dict[str, float]:
    """Worker seconds per phase summed over every timing line of the run directory."""
    totals: dict[str, float] = {}
    for timing in timings:
        for phase, value in timing.get('seconds', {}).items():
            totals[phase] = totals.get(phase, 0.0) + float(value)
    return totals
