"""Every run explores anew unless it resumes; --resume refuses a log of another world; `jointdep reset`."""

from __future__ import annotations

import dataclasses
import json
import re
import subprocess
from pathlib import Path
from typing import Any

import pytest

from jointdep_core.observation_log import LogWorld, append_observations, open_log, read_observation_log
from jointdep_core.observations import Observation
from jointdep_core.world import resolve_world, world_to_yaml
from jointdep_node.processes import find_executable
from support import ProcessGroup, wait_until

CABINET = resolve_world('pr2_cabinet')
LOGGED = [Observation(0, 'drawer', True, {'drawer': 0.0, 'key': 0.0}, 'sweep', 'xfirst'),
          Observation(0, 'key', False, {'drawer': 0.0, 'key': 0.0}, 'sweep', 'xfirst', index=1)]
RTF = re.compile(r'^real-time factor reached: (\d+\.\d\d) \(asked 10\)$', re.MULTILINE)


def _cabinet_log(path: Path) -> Path:
    """A log of pr2_cabinet as belief_node writes it: its world record, then observations."""
    open_log(path, LogWorld.of(CABINET))
    append_observations(path, LOGGED)
    return path


def _other_version_of_the_cabinet(tmp_path: Path) -> str:
    drawer = dataclasses.replace(CABINET.joint('drawer'), upper=0.30)
    file = tmp_path / 'pr2_cabinet_changed.yaml'
    file.write_text(world_to_yaml(dataclasses.replace(CABINET, joints=(drawer, CABINET.joint('key')))),
                    encoding='utf-8')
    return str(file)


@pytest.mark.parametrize('case', ['another_world', 'another_version', 'an_old_log_of_other_joints'])
def test_resume_of_a_log_written_for_another_world_is_refused_before_any_node_starts(
        ros_env: dict[str, str], tmp_path: Path, case: str) -> None:
    log = tmp_path / 'obs.jsonl'
    if case == 'an_old_log_of_other_joints':             # written before logs recorded their world
        append_observations(log, LOGGED)
        world, way_out = 'cupboard_with_lock', 'to continue it give its world;'
    else:
        _cabinet_log(log)
        world = 'cupboard_with_lock' if case == 'another_world' else _other_version_of_the_cabinet(tmp_path)
        way_out = 'to continue it give its world (--world pr2_cabinet, the same version);'
    before = log.read_bytes()
    run_dir = tmp_path / 'run'
    done = subprocess.run(['jointdep', 'explore', '--world', world, '--log', str(log), '--resume',
                           '--run-dir', str(run_dir), '--rate', '10'],
                          capture_output=True, text=True, timeout=120, env=ros_env)
    assert done.returncode == 2, done.stdout + done.stderr
    assert f'jointdep explore: --resume: {log} holds ' in done.stderr, done.stderr
    assert way_out in done.stderr and 'for a new exploration give another --log (or none)' in done.stderr
    assert 'Traceback' not in done.stderr
    assert list(run_dir.glob('*.log')) == []                # no node was started
    assert log.read_bytes() == before


def test_belief_node_refuses_to_start_on_a_log_of_another_world(processes: ProcessGroup, tmp_path: Path) -> None:
    log = _cabinet_log(tmp_path / 'obs.jsonl')
    proc = processes.start([str(find_executable('jointdep_ros', 'belief_node')), '--ros-args',
                            '-p', 'world:=cupboard_with_lock', '-p', f'log:={log}'], name='belief_node')
    assert wait_until(lambda: proc.poll() is not None, 60.0), processes.output(proc)
    assert proc.returncode == 2, processes.output(proc)
    output = processes.output(proc)
    assert f"cannot start: {log} holds an exploration of world 'pr2_cabinet'" in output
    assert 'give the world it was written for (parameter world), or another log (parameter log)' in output
    assert read_observation_log(log).observations == tuple(LOGGED)


def _explore(processes: ProcessGroup, name: str, *args: str, env: dict[str, str] | None = None) -> Any:
    return processes.start(['jointdep', 'explore', '--world', 'pr2_cabinet', '--rate', '10', '--candidates', '500',
                            *args], name=name, env=env)


def _finished(processes: ProcessGroup, proc: Any) -> str:
    assert wait_until(lambda: proc.poll() is not None, 600.0), processes.output(proc)
    assert proc.returncode == 0, processes.output(proc)
    return processes.output(proc)


def test_two_runs_in_one_run_folder_each_explore_anew_and_say_the_real_time_factor(processes: ProcessGroup,
                                                                                   tmp_path: Path) -> None:
    run_dir = tmp_path / 'run'
    records = []
    for number in (1, 2):
        record = tmp_path / f'record{number}.json'
        output = _finished(processes, _explore(processes, f'explore{number}', '--actions', '2', '--run-dir',
                                               str(run_dir), '--json', str(record)))
        rtf = RTF.search(output)
        assert rtf is not None and float(rtf[1]) > 0, output
        records.append(json.loads(record.read_text()))
        assert records[-1]['final']['real_time_factor'] == pytest.approx(float(rtf[1]), abs=0.005)
    logs = sorted(p for p in run_dir.glob('observations-*.jsonl') if not p.name.endswith('.motions.jsonl'))
    assert [Path(r['final']['log']) for r in records] == logs and len(logs) == 2
    for log, record in zip(logs, records):
        observations = read_observation_log(log).observations
        assert [o.joint for o in observations if o.source == 'sweep'] == ['drawer', 'key']   # each its own sweep
        assert {o.exploration for o in observations} == {record['exploration']}
        assert max(o.step for o in observations) == 2
    assert records[0]['exploration'] != records[1]['exploration']


def test_jointdep_reset_starts_a_running_graph_in_its_namespace_over(processes: ProcessGroup, ros_namespace: str,
                                                                     tmp_path: Path) -> None:
    """500 actions cannot end before the reset; the run is stopped once it went on after it."""
    log = tmp_path / 'obs.jsonl'
    resetting = f'{ros_namespace}/resetting'
    proc = _explore(processes, 'explore', '--actions', '500', '--rate', '5', '--namespace', resetting,
                    '--log', str(log), '--run-dir', str(tmp_path / 'run'))
    assert wait_until(lambda: log.exists() and len(read_observation_log(log).observations) >= 4, 300.0), \
        processes.output(proc)
    done = subprocess.run(['jointdep', 'reset', '--timeout', '30'], capture_output=True, text=True, timeout=90,
                          env=processes.env | {'ROS_NAMESPACE': resetting})
    assert done.returncode == 0, done.stdout + done.stderr + processes.output(proc)
    assert re.match(rf'reset {resetting}/jointdep/reset: \d+ observations cleared(; new log {re.escape(str(log))} '
                    rf'\(epoch 1\)|; the belief on {resetting}/jointdep/belief/latest is at epoch 1)', done.stdout), \
        done.stdout
    archived = read_observation_log(tmp_path / 'obs.1.jsonl').observations
    assert len(archived) >= 4
    # the exploration goes on from the prior, in the new log
    last = max(a.step for a in archived)
    assert wait_until(lambda: any(o.step > last for o in read_observation_log(log).observations), 300.0), \
        processes.output(proc)
    elsewhere = subprocess.run(['jointdep', 'reset', '--namespace', f'{ros_namespace}/elsewhere', '--timeout', '3'],
                               capture_output=True, text=True, timeout=60, env=processes.env)
    assert elsewhere.returncode == 1 and f'{ros_namespace}/elsewhere/jointdep/reset not available after 3 s' \
        in elsewhere.stderr
    assert read_observation_log(tmp_path / 'obs.1.jsonl').observations == archived


def test_reset_without_a_graph_says_where_it_looked(ros_env: dict[str, str], ros_namespace: str) -> None:
    done = subprocess.run(['jointdep', 'reset', '--timeout', '1'], capture_output=True, text=True, timeout=60,
                          env=ros_env)
    assert done.returncode == 1
    assert done.stderr.startswith(f'jointdep reset: {ros_namespace}/jointdep/reset not available after 1 s'), \
        done.stderr


@pytest.mark.parametrize('verb', [['explore', '--world', 'pr2_cabinet'], ['oracle', 'query', 'drawer'], ['reset']])
def test_a_bad_namespace_is_refused_with_a_message(ros_env: dict[str, str], verb: list[str]) -> None:
    for given, env in ((['--namespace', 'bad ns!'], {}), ([], {'ROS_NAMESPACE': '1cabinet'})):
        done = subprocess.run(['jointdep', *verb, *given], capture_output=True, text=True, timeout=60,
                              env=ros_env | env)
        assert done.returncode == 2, done.stdout + done.stderr
        assert 'Traceback' not in done.stderr
        assert re.search(r"argument --namespace: '(bad ns!|1cabinet)' is not a ROS namespace: namespace must not",
                         done.stderr), done.stderr
        assert ('(from ROS_NAMESPACE)' in done.stderr) == bool(env)


def test_a_namespace_without_a_leading_slash_is_taken_as_absolute() -> None:
    from jointdep_ros.cli.namespace import ros_namespace

    assert [ros_namespace(n) for n in ('', '/', 'cabinet', '/cabinet/one', '_x')] == \
        ['', '', '/cabinet', '/cabinet/one', '/_x']
    with pytest.raises(ValueError, match=r"'a//b' is not a ROS namespace: namespace must not contain repeated"):
        ros_namespace('a//b')
