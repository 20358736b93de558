"""The durable observation log: JSON lines appended with fsync, repaired after a crash, reset for good.

Files next to a log `obs.jsonl`:

- `obs.jsonl`: one observation per line, the current epoch's evidence. A line without "index" (written
  before observations had one) is numbered by the reader: the observations of one (exploration, step)
  in the order of the file, an exact copy of an earlier line getting that line's index.
- `obs.<n>.jsonl`: the log as it was when reset number n archived it.
- `obs.jsonl.world`: the world the log was written for, `{"world": name, "digest": "sha256:...",
  "joints": [...]}` (the digest is that of the world's canonical YAML), written when the log is
  made. A log without it (written before it existed) is still read; only its joint names can then
  be checked against a world.
- `obs.jsonl.resets`: one JSON line per reset, `{"epoch": n, "archive": "obs.<n>.jsonl", "keys": [...]}`,
  written (fsynced) before the archive is made. The keys are the identities of the cleared
  observations (`"exploration/step/index"`), so a restarted belief node can refuse them when a
  publisher's history offers them again, and the epoch (the number of resets) survives restarts.
  Keys of older ledgers are the observations' JSON lines; they are numbered within their step in
  their order, which gives the identities the log had, since a reset clears whole steps. A reset
  interrupted by a crash is finished by `open_log`.
- `obs.jsonl.revision`: `{"reserved": n}`, the highest belief revision the log's belief node may publish
  before it writes a higher one (see jointdep_core.revisions), so that a restarted node never publishes a revision
  lower than one published before, for the same log.

Power loss can cut the last line short: `repair_log` removes such a tail and reports the line; a
last line that is complete and only lacks its newline is kept, and the newline is written first by
the next append.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from jointdep_core.observations import Identity, Observation, ObservationError, format_identity, observation_identity
from jointdep_core.world_io import world_to_yaml
from jointdep_core.world_types import World

__all__ = ['LoadedLog', 'LogDamage', 'LogWorld', 'LogWorldError', 'ObservationLog',
           'ObservationLogError', 'Reset', 'ResetLedger', 'append_observations', 'archive_name',
           'check_log_world', 'check_writable', 'holds_observations', 'open_log', 'read_log_world',
           'read_observation_log', 'read_resets', 'repair_log', 'reset_log', 'replace_durably', 'resets_path',
           'world_path', 'write_log_world']

# How much of a damaged line a report shows.
PREVIEW = 60
# Belief revisions reserved by one write of the revision record: one fsync per this many publications.


class ObservationLogError(ObservationError):
    """The observation log cannot be read, written, repaired or reset; the message names the file."""


class LogWorldError(ObservationLogError):
    """The log was written for another world than the one it is opened with; the message says which."""


@dataclass(frozen=True)
class LogWorld:
    """The world a log was written for: its name, the digest of its canonical YAML, its joint names."""

    name: str
    digest: str
    joints: tuple[str, ...]

    @classmethod
    def of(cls, world: World) -> LogWorld:
        """The stamp of `world` (the same world loaded from its name or from its YAML gives the same digest)."""
        digest = hashlib.sha256(world_to_yaml(world).encode('utf-8')).hexdigest()
        return cls(world.name, f'sha256:{digest}', world.names)

    def __str__(self) -> str:
        """`world 'pr2_cabinet' (sha256:1a2b3c4d...)`."""
        return f'world {self.name!r} ({self.digest[:15]}...)'


@dataclass(frozen=True)
class LogDamage:
    """A last line cut short by a crash: its line number, where it started and how many bytes it had."""

    path: Path
    line: int
    offset: int
    length: int
    preview: str

    def __str__(self) -> str:
        """`path:LINE: ...`, a one-line report."""
        return (f'{self.path}:{self.line}: last line cut short after {self.length} bytes (a write interrupted '
                f'by a crash or power loss): {self.preview!r}')


@dataclass(frozen=True)
class ObservationLog:
    """What a log file held: every well-formed observation, one message per bad line, a cut last line."""

    observations: tuple[Observation, ...]
    problems: tuple[str, ...] = field(default=())
    damage: LogDamage | None = None


@dataclass(frozen=True)
class ResetLedger:
    """What the resets of a log left: how many there were and the identities of every observation they cleared."""

    epoch: int
    cleared: frozenset[Identity]
    archives: tuple[Path, ...] = ()
    last_keys: frozenset[Identity] = frozenset()


@dataclass(frozen=True)
class Reset:
    """One finished reset: the new epoch and where the old log went."""

    epoch: int
    archive: Path
    cleared: int


@dataclass(frozen=True)
class LoadedLog:
    """A log opened at start-up: its observations (minus cleared ones), problems, repaired damage, epoch."""

    path: Path
    observations: tuple[Observation, ...]
    problems: tuple[str, ...]
    damage: LogDamage | None
    epoch: int
    cleared: frozenset[Identity]
    created: bool
    finished_reset: Reset | None = None


def _parse_identity(key: str) -> Identity | None:
    """The identity a ledger key names (see observations.format_identity); None for a key that is not one."""
    exploration, _, rest = key.rpartition('/')
    exploration, slash, step = exploration.rpartition('/')
    if not slash or not step.isdigit() or not rest.isdigit():
        return None
    return exploration, int(step), int(rest)


def resets_path(path: str | Path) -> Path:
    """The reset ledger next to a log: `<log>.resets`."""
    log = Path(path)
    return log.with_name(log.name + '.resets')


def world_path(path: str | Path) -> Path:
    """The world record next to a log: `<log>.world`."""
    log = Path(path)
    return log.with_name(log.name + '.world')


def read_log_world(path: str | Path) -> LogWorld | None:
    """The world the log at `path` was written for; None for a log without a world record (an old one)."""
    record = world_path(path)
    if not record.exists():
        return None
    try:
        data = json.loads(record.read_text(encoding='utf-8'))
        name, digest, joints = data['world'], data['digest'], data['joints']
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError) as exc:
        raise ObservationLogError(f'{record}: not a world record of an observation log: {exc}') from exc
    if (not isinstance(name, str) or not isinstance(digest, str) or not isinstance(joints, list)
            or not all(isinstance(joint, str) for joint in joints)):
        raise ObservationLogError(f'{record}: expected "world" and "digest" strings and a list of "joints"')
    return LogWorld(name, digest, tuple(joints))


def write_log_world(path: str | Path, world: LogWorld) -> None:
    """Write the world record of the log at `path` durably."""
    payload = {'world': world.name, 'digest': world.digest, 'joints': list(world.joints)}
    replace_durably(world_path(path), payload, 'the world record')


def replace_durably(record: Path, payload: Mapping[str, object], what: str) -> None:
    """Write `payload` as one JSON line to `record` through a temporary file, fsynced, then renamed."""
    temporary = record.with_name(f'.{record.name}.tmp-{os.getpid()}')
    try:
        with open(temporary, 'wb') as stream:
            stream.write((json.dumps(payload) + '\n').encode('utf-8'))
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, record)
        _fsync_dir(record.parent)
    except OSError as exc:
        raise ObservationLogError(f'{record}: cannot write {what}: {exc}') from exc


def check_log_world(path: str | Path, world: LogWorld, observations: Sequence[Observation] | None = None) -> None:
    """Raise LogWorldError unless the log at `path` was written for `world`.

    A log with a world record must name the same world with the same digest; one without (an old
    log) must hold only observations of `world`'s joints (`observations`: already read; else read).
    """
    log = Path(path)
    found = read_log_world(log)
    if found is not None:
        if found.name != world.name:
            raise LogWorldError(f'{log} holds an exploration of {found}, not of {world}')
        if found.digest != world.digest:
            raise LogWorldError(f'{log} holds an exploration of another version of world {world.name!r} '
                                f'({found.digest[:15]}..., the given one is {world.digest[:15]}...)')
        return
    if observations is None:
        observations = read_observation_log(log).observations if log.exists() else ()
    joints = set(world.joints)
    other = next((o for o in observations if o.joint not in joints or set(o.positions) != joints), None)
    if other is not None:
        named = sorted({other.joint, *other.positions})
        raise LogWorldError(f'{log} holds observations of other joints than those of {world}: step {other.step} '
                            f'names {", ".join(named)}; the world has {", ".join(world.joints)}')


def holds_observations(path: str | Path) -> bool:
    """True when the log at `path` exists and has at least one observation."""
    log = Path(path)
    return log.is_file() and bool(read_observation_log(log).observations)


def archive_name(path: str | Path) -> Path:
    """The first free `<stem>.<n><suffix>` next to `path`, where a reset moves the old log."""
    log = Path(path)
    number = 1
    while True:
        candidate = log.with_name(f'{log.stem}.{number}{log.suffix}')
        if not candidate.exists():
            return candidate
        number += 1


def _fsync_dir(directory: Path) -> None:
    """Make a rename or a new file in `directory` durable."""
    fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def check_writable(path: str | Path) -> None:
    """Raise ObservationLogError unless the log's folder exists (or can be made) and takes an fsynced write.

    The probe is a small file written, fsynced and removed next to the log (a read-only or full
    file system fails here, at start-up, instead of at the first observation); an existing log must
    also open for appending.
    """
    log = Path(path)
    directory = log.parent
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ObservationLogError(f'{log}: cannot create the folder {directory}: {exc}') from exc
    if log.is_dir():
        raise ObservationLogError(f'{log}: is a folder, not an observation log')
    probe = directory / f'.{log.name}.probe-{os.getpid()}'
    try:
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        try:
            os.write(fd, b'x' * 4096)
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError as exc:
        raise ObservationLogError(f'{log}: the folder {directory} cannot be written '
                                  f'(read-only or full?): {exc}') from exc
    finally:
        try:
            probe.unlink()
        except OSError:
            pass
    if log.exists():
        try:
            with open(log, 'ab'):
                pass
        except OSError as exc:
            raise ObservationLogError(f'{log}: cannot be opened for appending: {exc}') from exc


def _parse(path: Path, number: int, raw: bytes) -> tuple[Observation, bool] | str:
    """The observation of one line and whether the line gives its index, or the problem `path:LINE: ...`."""
    try:
        text = raw.decode('utf-8')
    except UnicodeDecodeError as exc:
        return f'{path}:{number}: not valid UTF-8: {exc}'
    try:
        data = json.loads(text)
        return Observation.from_dict(data), isinstance(data, dict) and 'index' in data
    except json.JSONDecodeError as exc:
        return f'{path}:{number}: not valid JSON: {exc}'
    except ObservationError as exc:
        return f'{path}:{number}: {exc}'


class _Numbering:
    """Indexes for observations written without one: per (exploration, step), in the order they come."""

    def __init__(self) -> None:
        self._given: dict[tuple[str, int], dict[str, int]] = {}     # group -> JSON line -> index given to it
        self._count: dict[tuple[str, int], int] = {}

    def number(self, observation: Observation, indexed: bool) -> Observation:
        """The observation with its index: its own if `indexed`, else the next of its step (an exact copy of an
        earlier one gets that one's)."""
        group = observation.exploration, observation.step
        if not indexed:
            given = self._given.setdefault(group, {})
            text = observation.to_json()
            if text not in given:
                given[text] = self._count.get(group, 0)
                self._count[group] = given[text] + 1
            observation = replace(observation, index=given[text])
        else:
            self._count[group] = max(self._count.get(group, 0), observation.index + 1)
        return observation


def _split(data: bytes) -> tuple[list[bytes], bytes]:
    """The complete lines (newline removed) and the unterminated tail of a log's bytes."""
    cut = data.rfind(b'\n') + 1
    return data[:cut].split(b'\n')[:-1] if cut else [], data[cut:]


def read_observation_log(path: str | Path) -> ObservationLog:
    """Read a JSON-lines log; bad lines are reported as `path:LINE: problem` and skipped, blank lines ignored.

    An observation whose identity (`observation_identity`) an earlier line already has is a copy:
    the first is kept, the copy reported as a problem. Lines without an index are numbered (see the
    module docstring). An unterminated last line is kept if it is a complete observation, else it is
    reported as `damage` (a cut write), not as a problem.
    """
    log = Path(path)
    try:
        data = log.read_bytes()
    except OSError as exc:
        raise ObservationLogError(f'{log}: cannot read: {exc}') from exc
    lines, tail = _split(data)
    observations: list[Observation] = []
    problems: list[str] = []
    first_line: dict[Identity, int] = {}
    numbering = _Numbering()

    def take(number: int, parsed: tuple[Observation, bool]) -> None:
        observation = numbering.number(*parsed)
        identity = observation_identity(observation)
        if identity in first_line:
            problems.append(f'{log}:{number}: observation {format_identity(observation)} ({observation.joint}, '
                            f'{observation.source}) is already on line {first_line[identity]}: the copy is skipped')
            return
        first_line[identity] = number
        observations.append(observation)

    for number, raw in enumerate(lines, start=1):
        if not raw.strip():
            continue
        parsed = _parse(log, number, raw)
        if isinstance(parsed, str):
            problems.append(parsed)
        else:
            take(number, parsed)
    damage = None
    if tail.strip(b' \t\r'):
        parsed = _parse(log, len(lines) + 1, tail)
        if isinstance(parsed, str):
            damage = LogDamage(log, len(lines) + 1, len(data) - len(tail), len(tail),
                               tail[:PREVIEW].decode('utf-8', errors='replace'))
        else:
            take(len(lines) + 1, parsed)
    return ObservationLog(tuple(observations), tuple(problems), damage)


def repair_log(path: str | Path) -> LogDamage | None:
    """Cut a last line that a crash left incomplete (fsynced); returns what was removed, None if nothing was.

    A last line that parses as an observation is complete: it is kept and given its newline.
    """
    log = Path(path)
    if not log.exists():
        return None
    try:
        data = log.read_bytes()
        lines, tail = _split(data)
        if not tail:
            return None
        if not tail.strip(b' \t\r') or not isinstance(_parse(log, len(lines) + 1, tail), str):
            with open(log, 'ab') as stream:
                stream.write(b'\n')
                stream.flush()
                os.fsync(stream.fileno())
            return None
        keep = len(data) - len(tail)
        with open(log, 'r+b') as stream:
            stream.truncate(keep)
            stream.flush()
            os.fsync(stream.fileno())
    except OSError as exc:
        raise ObservationLogError(f'{log}: cannot repair: {exc}') from exc
    return LogDamage(log, len(lines) + 1, keep, len(tail), tail[:PREVIEW].decode('utf-8', errors='replace'))


def append_observations(path: str | Path, observations: Iterable[Observation]) -> None:
    """Append observations as lines, then flush and fsync so they survive a crash.

    If the file's last line lacks its newline (a complete line whose newline was lost), the newline
    is written first, so the appended line never joins it.
    """
    payload = ''.join(observation.to_json() + '\n' for observation in observations).encode('utf-8')
    log = Path(path)
    try:
        with open(log, 'a+b') as stream:
            size = stream.seek(0, os.SEEK_END)
            if size:
                stream.seek(size - 1)
                if stream.read(1) != b'\n':
                    payload = b'\n' + payload
            stream.write(payload)
            stream.flush()
            os.fsync(stream.fileno())
    except OSError as exc:
        cause = errno.errorcode.get(exc.errno or 0, 'OSError')
        raise ObservationLogError(f'{log}: cannot append ({cause}): {exc.strerror or exc}') from exc


def read_resets(path: str | Path) -> ResetLedger:
    """The reset ledger of a log (epoch 0 and nothing cleared when it has none)."""
    ledger = resets_path(path)
    if not ledger.exists():
        return ResetLedger(0, frozenset())
    try:
        data = ledger.read_bytes()
    except OSError as exc:
        raise ObservationLogError(f'{ledger}: cannot read: {exc}') from exc
    lines, _ = _split(data)
    epoch = 0
    cleared: set[Identity] = set()
    archives: list[Path] = []
    identities: set[Identity] = set()
    # a cut last record (the tail) is a reset that never happened: its archive was not made yet
    for number, raw in enumerate(lines, start=1):
        if not raw.strip():
            continue
        try:
            record = json.loads(raw.decode('utf-8'))
            number_of_reset, archive, keys = record['epoch'], record['archive'], record['keys']
        except (UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError) as exc:
            raise ObservationLogError(f'{ledger}:{number}: not a reset record: {exc}') from exc
        if (isinstance(number_of_reset, bool) or not isinstance(number_of_reset, int) or number_of_reset != epoch + 1
                or not isinstance(archive, str) or not isinstance(keys, list)
                or not all(isinstance(key, str) for key in keys)):
            raise ObservationLogError(f'{ledger}:{number}: expected reset {epoch + 1} with an archive name and '
                                      f'a list of keys')
        epoch = number_of_reset
        archives.append(ledger.with_name(archive))
        identities = _identities(f'{ledger}:{number}', keys)
        cleared.update(identities)
    return ResetLedger(epoch, frozenset(cleared), tuple(archives), frozenset(identities))


def _identities(where: str, keys: Sequence[str]) -> set[Identity]:
    """The identities a reset record's keys name: `exploration/step/index`, or (older ledgers) JSON lines of
    observations, numbered within their step in their order."""
    identities: set[Identity] = set()
    numbering = _Numbering()
    for key in keys:
        identity = _parse_identity(key)
        if identity is None:
            try:
                identity = observation_identity(numbering.number(Observation.from_json(key), False))
            except ObservationError as exc:
                raise ObservationLogError(f'{where}: key {key[:PREVIEW]!r} is neither exploration/step/index nor '
                                          f'an observation: {exc}') from exc
        identities.add(identity)
    return identities


def _finish_reset(path: Path, ledger: ResetLedger) -> Reset | None:
    """Finish a reset whose record was written but whose archive was not made (a crash in between).

    Only a log that holds nothing but the observations that reset cleared is moved: a log with
    newer evidence (an archive deleted by hand, say) is left alone.
    """
    if not ledger.archives or ledger.archives[-1].exists():
        return None
    archive = ledger.archives[-1]
    if not path.exists():
        archive.touch()
    else:
        content = read_observation_log(path)
        if content.problems or any(observation_identity(o) not in ledger.last_keys for o in content.observations):
            return None
        os.replace(path, archive)
    path.touch()
    _fsync_dir(path.parent)
    return Reset(ledger.epoch, archive, len(ledger.last_keys))


def reset_log(path: str | Path) -> Reset:
    """Archive the log and start an empty one, durably: the cleared identities are in the ledger before the move.

    After a crash at any point a restarted `open_log` sees either the old epoch with its log intact or
    the new epoch with an empty log, and never takes a cleared observation again.
    """
    log = Path(path)
    try:
        ledger = read_resets(log)
        current = read_observation_log(log).observations if log.exists() else ()
        keys = [format_identity(o) for o in sorted(current, key=observation_identity)]
        archive = archive_name(log)
        record = {'epoch': ledger.epoch + 1, 'archive': archive.name, 'keys': keys}
        with open(resets_path(log), 'a+b') as stream:
            data = stream.read() if stream.seek(0) == 0 else b''
            _, tail = _split(data)
            if tail:  # a record cut by a crash: that reset never happened (its archive was not made)
                stream.truncate(len(data) - len(tail))
            stream.seek(0, os.SEEK_END)
            stream.write(json.dumps(record).encode('utf-8') + b'\n')
            stream.flush()
            os.fsync(stream.fileno())
        if log.exists():
            os.replace(log, archive)
        else:
            archive.touch()
        log.touch()
        _fsync_dir(log.parent)
    except OSError as exc:
        raise ObservationLogError(f'{log}: cannot reset: {exc}') from exc
    return Reset(ledger.epoch + 1, archive, len(keys))


def open_log(path: str | Path, world: LogWorld | None = None) -> LoadedLog:
    """Everything a belief node does with its log at start-up, in order.

    Check the folder can be written, finish an interrupted reset, cut a damaged last line, create
    the log if there is none, read it, and drop any observation a reset cleared. With `world`, a
    log written for another world raises LogWorldError, and a log without a world record gets
    `world`'s.
    """
    log = Path(path).expanduser()
    check_writable(log)
    ledger = read_resets(log)
    try:
        finished = _finish_reset(log, ledger)
    except OSError as exc:
        raise ObservationLogError(f'{log}: cannot finish the interrupted reset {ledger.epoch}: {exc}') from exc
    damage = repair_log(log)
    created = not log.exists()
    if created:
        try:
            log.touch()
            _fsync_dir(log.parent)
        except OSError as exc:
            raise ObservationLogError(f'{log}: cannot create: {exc}') from exc
    content = read_observation_log(log)
    if world is not None:
        check_log_world(log, world, content.observations)
        if not world_path(log).exists():
            write_log_world(log, world)
    kept = tuple(o for o in content.observations if observation_identity(o) not in ledger.cleared)
    problems = list(content.problems)
    if len(kept) != len(content.observations):
        problems.append(f'{log}: {len(content.observations) - len(kept)} observations cleared by a reset '
                        'were in the log; not used')
    return LoadedLog(log, kept, tuple(problems), damage, ledger.epoch, ledger.cleared, created, finished)
