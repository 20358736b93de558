"""The output directory of a run: run.json, episodes.jsonl (one line per episode and step), timings.jsonl."""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from jointdep_sim.experiment.configuration import Configuration
from jointdep_sim.experiment.errors import ExperimentError

__all__ = ['EpisodeKey', 'RunStore']

EpisodeKey = tuple[int, str, bool]          # (environment seed, strategy, change points)


class RunStore:
    """Finished episodes of one (seed, actions) run in `out`, appended durably, rewritten in canonical order."""

    def __init__(self, out: Path, *, seed: int, actions: int, world: str = 'random', runner: str = 'batch',
                 max_masters: int = 2) -> None:
        """Open or create `out`; a directory holding a run with another seed or action count is refused."""
        self.out = out
        self.actions = actions
        self.episodes_path = out / 'episodes.jsonl'
        self.timings_path = out / 'timings.jsonl'
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ExperimentError(f'--out {out}: cannot create: {exc}') from exc
        settings = {'seed': seed, 'actions': actions, 'world': world, 'runner': runner, 'max_masters': max_masters}
        run_path = out / 'run.json'
        if run_path.exists():
            try:
                stored = json.loads(run_path.read_text(encoding='utf-8'))
            except (OSError, json.JSONDecodeError) as exc:
                raise ExperimentError(f'{run_path}: unreadable: {exc}') from exc
            if stored != settings:
                raise ExperimentError(
                    f'{run_path}: holds a run with {stored}, not {settings}; choose another --out')
        else:
            _write_atomically(run_path, json.dumps(settings) + '\n')
        self.records: dict[EpisodeKey, list[dict[str, Any]]] = self._load()
        self.rewrite()

    def _load(self) -> dict[EpisodeKey, list[dict[str, Any]]]:
        """Complete episodes of episodes.jsonl; partial episodes and unreadable lines (a torn write) are dropped."""
        if not self.episodes_path.exists():
            return {}
        grouped: dict[EpisodeKey, dict[int, dict[str, Any]]] = {}
        with open(self.episodes_path, encoding='utf-8') as stream:
            for line in stream:
                try:
                    record = json.loads(line)
                    key = (int(record['env']), str(record['strategy']), bool(record['cpd']))
                    grouped.setdefault(key, {})[int(record['step'])] = record
                except (json.JSONDecodeError, KeyError, TypeError, ValueError):
                    continue
        steps = set(range(self.actions + 1))
        return {key: [by_step[k] for k in sorted(by_step)] for key, by_step in grouped.items()
                if set(by_step) == steps}

    def finished(self, env: int, configuration: Configuration) -> bool:
        """Whether the episode is already stored."""
        return (env, configuration.strategy, configuration.cpd) in self.records

    def add(self, lines: Sequence[dict[str, Any]], timing: Mapping[str, Any]) -> None:
        """Append one finished episode's step lines and its timing, flushed and fsynced."""
        first = lines[0]
        self.records[(int(first['env']), str(first['strategy']), bool(first['cpd']))] = list(lines)
        _append(self.episodes_path, lines)
        _append(self.timings_path, [timing])

    def add_timing(self, timing: Mapping[str, Any]) -> None:
        """Append a timing line that belongs to no episode (an environment's sweep)."""
        _append(self.timings_path, [timing])

    def all_lines(self) -> list[dict[str, Any]]:
        """Every stored step line in canonical order: environment, configuration rank, step."""
        keys = sorted(self.records, key=lambda k: (k[0], Configuration(k[1], k[2]).rank))
        return [line for key in keys for line in self.records[key]]

    def rewrite(self) -> None:
        """Replace episodes.jsonl by its complete episodes in canonical order (atomic rename)."""
        _write_atomically(self.episodes_path, ''.join(_dump(line) for line in self.all_lines()))

    def timings(self) -> list[dict[str, Any]]:
        """Every readable line of timings.jsonl."""
        if not self.timings_path.exists():
            return []
        result = []
        with open(self.timings_path, encoding='utf-8') as stream:
            for line in stream:
                try:
                    result.append(json.loads(line))
                except json.JSONDecodeError:
                    continue
        return result


def _dump(record: Mapping[str, Any]) -> str:
    return json.dumps(record, allow_nan=False, sort_keys=True) + '\n'


def _append(path: Path, records: Iterable[Mapping[str, Any]]) -> None:
    try:
        with open(path, 'a', encoding='utf-8') as stream:
            stream.write(''.join(_dump(record) for record in records))
            stream.flush()
            os.fsync(stream.fileno())
    except OSError as exc:
        raise ExperimentError(f'{path}: cannot append: {exc}') from exc


def _write_atomically(path: Path, text: str) -> None:
    temporary = path.with_name(path.name + '.tmp')
    try:
        with open(temporary, 'w', encoding='utf-8') as stream:
            stream.write(text)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except OSError as exc:
        raise ExperimentError(f'{path}: cannot write: {exc}') from exc
