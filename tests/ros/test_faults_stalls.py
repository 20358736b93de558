"""Faults that used to stall an exploration silently: a log that turns read-only, a node that stops answering.

The log's folder (or only cpd_node's motion journal) is made read-only only inside a private mount namespace of
the run (`unshare --mount`, a bind mount onto itself, remounted read-only): the host's mounts are not touched,
and the files stay where they are when the run's namespace ends, for the `--resume` run.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
from pathlib import Path

from jointdep_core.observations import MOTION_SOURCES, SWEEP, observation_identity, read_observation_log
from jointdep_ros.explore_run import motion_journal
from support import wait_until

ACTIONS = 6
RATE = 4             # simulated seconds per wall second (see test_faults.py)
STOP_AT = 4          # observation-log lines (2 of the sweep, then steps) when the folder turns read-only
RUN_LIMIT = 300.0    # [s] generous bound of a run on a loaded 2-core machine
FAIL_LIMIT = 60.0    # [s] bound of the wait for the run to end once its log cannot be written


def _cpd_node_of(run_dir: Path) -> int | None:
    """The pid of the cpd_node started with a world file from `run_dir`, None before it runs."""
    for proc in Path('/proc').iterdir():
        try:
            args = (proc / 'cmdline').read_bytes().split(b'\0')
        except OSError:
            continue
        if proc.name.isdigit() and any(str(run_dir).encode() in arg for arg in args) and \
                any(Path(arg.decode(errors='replace')).name == 'cpd_node' for arg in args[:2]):
            return int(proc.name)
    return None


def _lines(log: Path) -> int:
    return len(log.read_text().splitlines()) if log.exists() else 0


def _explore(tmp_path: Path, log: Path, record: Path, *extra: str) -> list[str]:
    return ['jointdep', 'explore', '--world', 'pr2_cabinet', '--actions', str(ACTIONS), '--rate', str(RATE),
            '--candidates', '1000', '--run-dir', str(tmp_path / 'run'), '--log', str(log), '--json', str(record),
            *extra]


def test_a_log_that_turns_read_only_ends_the_run_at_once_and_resume_loses_nothing(processes, tmp_path: Path) -> None:
    folder = tmp_path / 'logs'
    folder.mkdir()
    log, record_path = folder / 'obs.jsonl', tmp_path / 'record.json'
    command = ' '.join(_explore(tmp_path, log, record_path))
    proc = processes.start(['unshare', '--mount', '--propagation', 'private', 'sh', '-c',
                            f'mount --bind {folder} {folder} && exec {command}'], name='explore')
    assert wait_until(lambda: _lines(log) >= STOP_AT or proc.poll() is not None, RUN_LIMIT), processes.output(proc)
    assert proc.poll() is None, processes.output(proc)
    remounts: list[subprocess.CompletedProcess[str]] = []

    def read_only() -> bool:        # busy while a node has a file of the folder open for writing: again
        remounts.append(subprocess.run(['nsenter', '-t', str(proc.pid), '-m', 'mount', '-o', 'remount,bind,ro',
                                        str(folder)], capture_output=True, text=True, timeout=30))
        return remounts[-1].returncode == 0

    assert wait_until(read_only, 30.0, interval=0.2), remounts[-1].stderr
    logged = read_observation_log(log).observations
    assert wait_until(lambda: proc.poll() is not None, FAIL_LIMIT), processes.output(proc)
    output = processes.output(proc)
    assert proc.returncode == 1, output
    # the console names the file and the cause (cpd_node's journal beside it may not have been written before
    # the run ended: see the test of a journal that cannot be written)
    assert f'{log}: cannot append (EROFS): Read-only file system' in output, output
    record = json.loads(record_path.read_text())
    assert record['status'] == 'failed' and str(log) in record['error']
    # the observation belief_node could not log is in the record, and not in the log
    seen = {(o['step'], o['index']) for o in record['observations']}
    in_log = {(o.step, o.index) for o in read_observation_log(log).observations}
    assert in_log == {(o.step, o.index) for o in logged}
    assert seen > in_log, (seen, in_log)

    resumed = processes.start(_explore(tmp_path, log, tmp_path / 'resumed.json', '--resume'), name='resume')
    assert wait_until(lambda: resumed.poll() is not None, RUN_LIMIT), processes.output(resumed)
    assert resumed.returncode == 0, processes.output(resumed)
    final = read_observation_log(log)
    assert final.problems == () and final.damage is None
    assert final.observations[:len(logged)] == logged
    identities = [observation_identity(o) for o in final.observations]
    assert len(set(identities)) == len(identities)
    steps = sorted(o.step for o in final.observations if o.source not in (SWEEP, *MOTION_SOURCES))
    assert steps == list(range(1, ACTIONS + 1)), steps


def test_a_motion_journal_that_cannot_be_written_is_named_on_the_console_and_the_run_goes_on(
        processes, tmp_path: Path) -> None:
    # a first action writes the log and the journal; the run that continues it keeps the journal (a fresh run
    # removes a journal found next to an empty log), which only in its mount namespace is a read-only file
    log, record_path = tmp_path / 'obs.jsonl', tmp_path / 'record.json'
    journal = motion_journal(log)
    first = processes.start(_explore(tmp_path, log, tmp_path / 'first.json', '--actions', '1'), name='first')
    assert wait_until(lambda: first.poll() is not None, RUN_LIMIT), processes.output(first)
    assert first.returncode == 0 and journal.is_file(), processes.output(first)
    journaled = journal.read_bytes()
    command = ' '.join(_explore(tmp_path, log, record_path, '--resume'))
    proc = processes.start(['unshare', '--mount', '--propagation', 'private', 'sh', '-c',
                            f'mount --bind {journal} {journal} && mount -o remount,bind,ro {journal} '
                            f'&& exec {command}'], name='explore')
    assert wait_until(lambda: proc.poll() is not None, RUN_LIMIT), processes.output(proc)
    output = processes.output(proc)
    assert proc.returncode == 0, output
    assert f'error      cpd_node: {journal}: cannot append to the motion journal: ' in output, output
    assert 'journal off' in output, output
    assert journal.read_bytes() == journaled
    steps = sorted(o.step for o in read_observation_log(log).observations if o.source not in (SWEEP, *MOTION_SOURCES))
    assert steps == list(range(1, ACTIONS + 1)), steps
    record = json.loads(record_path.read_text())
    assert record['status'] == 'completed'
    assert any(line.startswith('cpd_node: ') and 'journal off' in line for line in record['node_errors'])


def test_a_cpd_node_that_stops_answering_is_named_on_the_console_and_the_run_goes_on(
        processes, tmp_path: Path) -> None:
    log, record_path = tmp_path / 'obs.jsonl', tmp_path / 'record.json'
    proc = processes.start(_explore(tmp_path, log, record_path), name='explore')
    assert wait_until(lambda: _lines(log) >= STOP_AT or proc.poll() is not None, RUN_LIMIT), processes.output(proc)
    pid = _cpd_node_of(tmp_path / 'run')
    assert proc.poll() is None and pid is not None, processes.output(proc)
    os.kill(pid, signal.SIGSTOP)       # while the exploration moves on: its next motion goes unheard
    try:
        assert wait_until(lambda: 'error      maxce_node: cpd_node has not answered for' in processes.output(proc)
                          or proc.poll() is not None, RUN_LIMIT), processes.output(proc)
    finally:
        os.kill(pid, signal.SIGCONT)
    assert wait_until(lambda: proc.poll() is not None, RUN_LIMIT), processes.output(proc)
    output = processes.output(proc)
    assert proc.returncode == 0, output
    assert 'error      maxce_node: cpd_node has not answered for 10 s: no new borders of' in output, output
    steps = sorted(o.step for o in read_observation_log(log).observations if o.source not in (SWEEP, *MOTION_SOURCES))
    assert steps == list(range(1, ACTIONS + 1)), steps
    record = json.loads(record_path.read_text())
    assert any(line.startswith('maxce_node: cpd_node has not answered for') for line in record['node_errors'])


def test_a_cpd_node_stopped_past_its_dds_lease_has_the_motion_it_missed_made_again_and_the_run_goes_on(
        processes, tmp_path: Path) -> None:
    # stopped past the DDS lease, cpd_node leaves the graph, and once every node sending to it has dropped it (the
    # wait for the 40 s notice: at least 20 s past the lease) the joint states of that time are lost to it: the
    # motion made meanwhile is never counted. Back, cpd_node hears the joint where it went without a count, and the
    # explorer makes the motion again (SIGCONT just after the lease, the publisher's history can still bring it the
    # motion, counted late)
    log, record_path = tmp_path / 'obs.jsonl', tmp_path / 'record.json'
    cpd_log = tmp_path / 'run' / 'cpd_node.log'
    proc = processes.start(_explore(tmp_path, log, record_path), name='explore')
    assert wait_until(lambda: _lines(log) >= STOP_AT or proc.poll() is not None, RUN_LIMIT), processes.output(proc)
    pid = _cpd_node_of(tmp_path / 'run')
    assert proc.poll() is None and pid is not None, processes.output(proc)
    os.kill(pid, signal.SIGSTOP)
    try:
        for notice in ('cpd_node has left the graph', 'cpd_node has not answered for 40 s'):
            assert wait_until(lambda: f'error      maxce_node: {notice}' in processes.output(proc)
                              or proc.poll() is not None, RUN_LIMIT), processes.output(proc)
    finally:
        heard_before = len(cpd_log.read_text())
        os.kill(pid, signal.SIGCONT)
    assert wait_until(lambda: proc.poll() is not None, RUN_LIMIT), processes.output(proc)
    output = processes.output(proc)
    assert proc.returncode == 0, output
    missed = re.search(r'error      maxce_node: cpd_node missed the motion of (\w+): it hears \1 at [-\d.e]+, not at '
                       r'[-\d.e]+ any more, and has not counted a motion .*; the motion is made again', output)
    assert missed is not None, output
    # the motion made again (back to where it started, then forth) is counted and learned from by cpd_node
    learned = re.findall(rf'motion (\d+) of {missed.group(1)}: \d+ samples', cpd_log.read_text()[heard_before:])
    assert len(learned) >= 2, cpd_log.read_text()
    steps = sorted(o.step for o in read_observation_log(log).observations if o.source not in (SWEEP, *MOTION_SOURCES))
    assert steps == list(range(1, ACTIONS + 1)), steps
    record = json.loads(record_path.read_text())
    assert record['status'] == 'completed'
    assert any(line.startswith('maxce_node: cpd_node missed the motion of') for line in record['node_errors'])


def test_an_old_motion_journal_beside_an_empty_log_that_cannot_be_removed_is_a_clear_error(
        processes, tmp_path: Path) -> None:
    folder = tmp_path / 'logs'
    folder.mkdir()
    log, record_path = folder / 'obs.jsonl', tmp_path / 'record.json'
    log.write_bytes(b'')
    journal = motion_journal(log)
    journal.write_text('{}\n')
    command = ' '.join(_explore(tmp_path, log, record_path))
    proc = processes.start(['unshare', '--mount', '--propagation', 'private', 'sh', '-c',
                            f'mount --bind {folder} {folder} && mount -o remount,bind,ro {folder} && exec {command}'],
                           name='explore')
    assert wait_until(lambda: proc.poll() is not None, RUN_LIMIT), processes.output(proc)
    output = processes.output(proc)
    assert proc.returncode == 1, output
    assert (f'jointdep explore: {journal}: cannot remove the motion journal of an earlier exploration (EROFS: '
            'Read-only file system)') in output, output
    assert 'Remove it, or give a --log in a folder that can be written' in output, output
    assert 'Traceback' not in output, output
    assert journal.read_text() == '{}\n'
    record = json.loads(record_path.read_text())
    assert record['status'] == 'failed' and str(journal) in record['error']
