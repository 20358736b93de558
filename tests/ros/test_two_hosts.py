"""The robot on another host: fake_pr2 in one network namespace, the workstation graph in another, one veth between.

Each test makes two network namespaces of its own (names with this process's id) joined by a veth pair
with 10.231.0.1/30 (robot) and 10.231.0.2/30 (workstation), and removes them at the end, failed or not;
no traffic goes anywhere else. As on a robot, whose drivers run before a workstation graph is started,
the robot side comes first: fake_pr2 with the parameters `jointdep explore` would give it
(robot_side_parameters), waited for from the robot's namespace (wait_ready.py); then the workstation runs
`jointdep explore --attach` (cpd_node, belief_node, maxce_node, oracle_node and the monitor).

DDS settings on both sides (docs/two-hosts.md): the same ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET,
ROS_STATIC_PEERS=<the other side>, FASTDDS_BUILTIN_TRANSPORTS=UDPv4 (two network namespaces share /dev/shm,
which two real hosts do not: only UDP may cross the link).

Every run must give the exploration of the one-host run of the same seed: the same actions, answers,
reached configurations, segment-border learning, observation log and final belief. Needs root and
`ip netns` (and `tc` for the rate limit): without them the tests fail, saying so.
"""

from __future__ import annotations

import itertools
import json
import os
import re
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from jointdep_core.observations import MOTION_SOURCES, SWEEP, observation_identity, read_observation_log
from jointdep_node.processes import ros_arguments
from jointdep_ros.explore_run import graph_remaps, robot_side_parameters
from support import ProcessGroup, claim_domain, wait_until

ROBOT_ADDRESS = '10.231.0.1'
WORKSTATION_ADDRESS = '10.231.0.2'
WORLD = 'pr2_cabinet'
ACTIONS = 6
RATE = 4                # simulated seconds per wall second, as test_faults (10 stalls the stream on a busy machine)
EXPLORE = ('--world', WORLD, '--actions', str(ACTIONS), '--rate', str(RATE), '--candidates', '1000',
           '--seed', '3')
RUN_LIMIT = 300.0       # [s] generous: a run takes about 30 s on a loaded 2-core machine
PARTITION = 5.0         # [s] the link is down this long, mid-exploration (the fault itself)
PARTITION_AT = 4        # observation-log lines (2 of the sweep, then steps) when the link goes down
LIMIT = ('rate', '2mbit', 'burst', '32kbit', 'latency', '400ms')     # tbf, on both ends of the link
MOTION = re.compile(r'motion (\d+) of (\w+)(?:: (\d+) samples, (\d+) change points| not learned from: (.*))$', re.M)
NODE_LOGS = ('cpd_node', 'belief_node', 'maxce_node', 'oracle_node', 'fake_pr2')
READY_WAIT = 60.0       # [s] for fake_pr2 to say it is ready (it takes about 2 s)
WAIT_READY = Path(__file__).with_name('wait_ready.py')

_namespaces = itertools.count()


# --- the two hosts ---------------------------------------------------------------------------------------

def _require_namespaces() -> None:
    """Fail (never skip) when this machine cannot make network namespaces."""
    if os.geteuid() != 0:
        pytest.fail(f'test_two_hosts needs root to create network namespaces (running as uid {os.geteuid()})')
    if shutil.which('ip') is None:
        pytest.fail('test_two_hosts needs `ip netns` (iproute2): no `ip` on PATH')
    listed = subprocess.run(['ip', 'netns', 'list'], capture_output=True, text=True, timeout=30, check=False)
    if listed.returncode != 0:
        pytest.fail(f'test_two_hosts needs `ip netns`: `ip netns list` failed: {listed.stderr.strip()}')


def _ip(*args: str) -> str:
    done = subprocess.run(['ip', *args], capture_output=True, text=True, timeout=30, check=False)
    if done.returncode != 0:
        raise AssertionError(f'ip {" ".join(args)} failed: {done.stderr.strip()}')
    return done.stdout


@dataclass(frozen=True)
class Hosts:
    """Two network namespaces and the veth between them (`robot_link` in `robot`, `workstation_link` in the other)."""

    robot: str
    workstation: str
    robot_link: str
    workstation_link: str

    def set_link(self, up: bool) -> None:
        """The robot's end of the veth up or down (the peer's carrier follows)."""
        _ip('-n', self.robot, 'link', 'set', self.robot_link, 'up' if up else 'down')

    def limit(self) -> None:
        """Token-bucket rate limit LIMIT on both ends, so each direction is limited."""
        if shutil.which('tc') is None:
            pytest.fail('the rate-limited run needs `tc` (iproute2): no `tc` on PATH')
        for namespace, link in ((self.robot, self.robot_link), (self.workstation, self.workstation_link)):
            _ip('netns', 'exec', namespace, 'tc', 'qdisc', 'add', 'dev', link, 'root', 'tbf', *LIMIT)

    def qdisc_stats(self) -> dict[str, str]:
        """`tc -s qdisc` of both ends (bytes and packets sent, dropped, overlimits)."""
        return {namespace: ' '.join(_ip('netns', 'exec', namespace, 'tc', '-s', 'qdisc', 'show', 'dev', link).split())
                for namespace, link in ((self.robot, self.robot_link), (self.workstation, self.workstation_link))}


@pytest.fixture
def make_hosts() -> Iterator[Any]:
    """A function making two fresh namespaces joined by a veth pair, each with `lo` up; all removed at the end.

    Called in the test, not made by the fixture, so that a machine without root or `ip netns` fails the
    test itself (FAILED, not an error in setup).
    """
    created: list[str] = []

    def make() -> Hosts:
        _require_namespaces()
        number = next(_namespaces)
        tag = f'{os.getpid()}-{number}'
        short = f'{os.getpid():x}{number}'[-9:]              # interface names: at most 15 characters
        hosts = Hosts(f'jointdep-{tag}-robot', f'jointdep-{tag}-workstation', f'jdr{short}', f'jdw{short}')
        for namespace in (hosts.robot, hosts.workstation):
            _ip('netns', 'add', namespace)
            created.append(namespace)
        # made inside the namespaces: the pair never exists in this machine's own namespace
        _ip('link', 'add', hosts.robot_link, 'netns', hosts.robot, 'type', 'veth',
            'peer', 'name', hosts.workstation_link, 'netns', hosts.workstation)
        for namespace, link, address in ((hosts.robot, hosts.robot_link, ROBOT_ADDRESS),
                                         (hosts.workstation, hosts.workstation_link, WORKSTATION_ADDRESS)):
            _ip('-n', namespace, 'addr', 'add', f'{address}/30', 'dev', link)
            _ip('-n', namespace, 'link', 'set', 'lo', 'up')
            _ip('-n', namespace, 'link', 'set', link, 'up')
        return hosts

    try:
        yield make
    finally:
        failures = []
        for namespace in reversed(created):     # deleting a namespace deletes its end of the veth, and so the pair
            done = subprocess.run(['ip', 'netns', 'del', namespace], capture_output=True, text=True, timeout=30,
                                  check=False)
            if done.returncode != 0:
                failures.append(f'{namespace}: {done.stderr.strip()}')
        if failures:
            raise AssertionError(f'could not remove network namespaces: {failures}')


def _side_env(base: Mapping[str, str], peer: str) -> dict[str, str]:
    """One side's DDS settings: discovery beyond loopback, the other side as static peer, UDP only (no shm)."""
    env = dict(base)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SUBNET'
    env['ROS_STATIC_PEERS'] = peer
    env['FASTDDS_BUILTIN_TRANSPORTS'] = 'UDPv4'
    return env


# --- one run ---------------------------------------------------------------------------------------------

@dataclass
class Run:
    """What a finished exploration left: its record, observation log, motions cpd_node learned, node logs."""

    record: dict[str, Any]
    observations: list[Any]
    motions: list[tuple[str, ...]]
    logs: dict[str, str]

    @property
    def steps(self) -> list[tuple[Any, ...]]:
        """Action target, queried joint, answer, failed motion and reached configuration of every step."""
        return [(s['step'], s['query_joint'], s['locked'], s['failed_motion'], s['target'], s['reached'])
                for s in self.record['steps']]

    @property
    def logged(self) -> list[tuple[Any, ...]]:
        """The observation log without the exploration id (which is new per run)."""
        return [(o.step, o.joint, o.locked, dict(o.positions), o.source, o.p_wrong) for o in self.observations]


def _finish(processes: ProcessGroup, proc: Any, run_dir: Path, robot_log: str | None = None) -> Run:
    """The run of `jointdep explore` `proc`; `robot_log`: fake_pr2's, when the test started it (else in run_dir)."""
    assert wait_until(lambda: proc.poll() is not None, RUN_LIMIT), processes.output(proc)
    assert proc.returncode == 0, processes.output(proc)
    record = json.loads((run_dir / 'record.json').read_text())
    logged = read_observation_log(run_dir / 'observations.jsonl')
    assert logged.problems == ()
    logs = {node: (run_dir / f'{node}.log').read_text(errors='replace') for node in NODE_LOGS
            if robot_log is None or node != 'fake_pr2'}
    if robot_log is not None:
        logs['fake_pr2'] = robot_log
    motions = [tuple(m.groups(default='')) for m in MOTION.finditer(logs['cpd_node'])]
    return Run(record, list(logged.observations), motions, logs)


def _explore_args(run_dir: Path) -> list[str]:
    return ['jointdep', 'explore', *EXPLORE, '--run-dir', str(run_dir), '--log', str(run_dir / 'observations.jsonl'),
            '--json', str(run_dir / 'record.json')]


class Reference:
    """The one-host run, started at once and waited for when first needed (it runs beside the first two-host run)."""

    def __init__(self, tmp: Path, env: Mapping[str, str]) -> None:
        self.group = ProcessGroup(tmp, env)
        self.run_dir = tmp / 'run'
        self.started = time.monotonic()
        self.proc = self.group.start(_explore_args(self.run_dir), name='explore')
        self._run: Run | None = None

    def result(self) -> Run:
        """The finished run (waits for it the first time)."""
        if self._run is None:
            self._run = _finish(self.group, self.proc, self.run_dir)
            print(f'\none host: {time.monotonic() - self.started:.1f} s wall '
                  f'(record {self._run.record["final"]["wall_time_s"]:.1f} s)')
        return self._run


@pytest.fixture(scope='module')
def one_host(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Reference]:
    """The reference: the same exploration with every node on this host (loopback), as the other tests run it."""
    tmp = tmp_path_factory.mktemp('one_host')
    domain, lock = claim_domain()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    env.pop('ROS_STATIC_PEERS', None)
    reference = None
    try:
        reference = Reference(tmp, env)
        yield reference
    finally:
        if reference is not None:
            reference.group.stop_all()
        os.close(lock)


def _start_robot(hosts: Hosts, processes: ProcessGroup, robot_env: Mapping[str, str], run_dir: Path) -> Any:
    """fake_pr2 in the robot's namespace with the parameters `jointdep explore` gives it, once it says it is ready."""
    parameters = robot_side_parameters(WORLD, float(RATE), run_dir)
    remaps = graph_remaps(robot_env['ROS_NAMESPACE'])
    robot = processes.start(['ip', 'netns', 'exec', hosts.robot, 'jointdep', 'run', 'jointdep_sim', 'fake_pr2',
                             *ros_arguments(parameters, remaps)], name='fake_pr2', env=dict(robot_env))
    waiter = processes.start(['ip', 'netns', 'exec', hosts.robot, sys.executable, str(WAIT_READY), str(READY_WAIT),
                              'fake_pr2'], name='wait_fake_pr2', env=dict(robot_env))
    assert wait_until(lambda: waiter.poll() is not None, 2 * READY_WAIT), processes.output(waiter)
    assert waiter.returncode == 0, processes.output(waiter) + processes.output(robot)
    return robot


def _two_hosts(hosts: Hosts, processes: ProcessGroup, ros_env: Mapping[str, str], tmp_path: Path,
               fault: Any = None) -> Run:
    """The exploration with fake_pr2 on the robot side, the rest on the workstation side; `fault(log)` meanwhile."""
    robot_env = _side_env(ros_env, WORKSTATION_ADDRESS)
    workstation_env = _side_env(ros_env, ROBOT_ADDRESS)
    run_dir = tmp_path / 'run'
    robot = _start_robot(hosts, processes, robot_env, run_dir)
    started = time.monotonic()
    explore = processes.start(['ip', 'netns', 'exec', hosts.workstation, *_explore_args(run_dir), '--attach'],
                              name='explore', env=workstation_env)
    if fault is not None:
        fault(explore, run_dir / 'observations.jsonl')
    run = _finish(processes, explore, run_dir, robot_log=processes.output(robot))
    wall = time.monotonic() - started
    print(f'\ntwo hosts: {wall:.1f} s wall (record {run.record["final"]["wall_time_s"]:.1f} s)')
    return run


def _assert_every_observation_once(run: Run) -> None:
    identities = [observation_identity(o) for o in run.observations]
    assert len(set(identities)) == len(identities), 'an observation was logged twice'
    assert sorted(o.joint for o in run.observations if o.source == SWEEP) == ['drawer', 'key']
    steps = [o.step for o in run.observations if o.source not in (SWEEP, *MOTION_SOURCES)]
    assert sorted(steps) == list(range(1, ACTIONS + 1)), steps
    assert run.record['final']['skipped_steps'] == []
    assert run.record['final']['observations'] == len(run.observations)


def _assert_same_exploration(run: Run, reference: Run) -> None:
    """The same steps, log, learned motions and final belief as the one-host run."""
    assert run.steps == reference.steps
    assert run.logged == reference.logged
    assert run.motions == reference.motions                 # every motion with the same number of joint states
    assert run.record['borders'] == reference.record['borders']
    for joint, posterior in reference.record['final']['belief'].items():
        np.testing.assert_allclose([run.record['final']['belief'][joint][c] for c in posterior],
                                   list(posterior.values()), rtol=0, atol=1e-12, err_msg=joint)


def _assert_nothing_dropped(run: Run) -> None:
    for node in ('cpd_node', 'belief_node', 'maxce_node'):
        assert 'dropped' not in run.logs[node] and 'rejected' not in run.logs[node], (node, run.logs[node][-2000:])


# --- the tests -------------------------------------------------------------------------------------------

def test_the_robot_on_another_host_gives_the_exploration_of_one_host(
        make_hosts: Any, one_host: Reference, processes: ProcessGroup, ros_env: dict[str, str], tmp_path: Path) -> None:
    hosts = make_hosts()
    run = _two_hosts(hosts, processes, ros_env, tmp_path)
    assert 'world pr2_cabinet' in run.logs['fake_pr2']
    _assert_every_observation_once(run)
    _assert_same_exploration(run, one_host.result())
    _assert_nothing_dropped(run)
    print(f'observations {len(run.observations)}, motions learned {len(run.motions)}, '
          f'final correct {run.record["final"]["correct"]} of {run.record["final"]["joints"]}')


def test_a_2_mbit_link_loses_and_duplicates_nothing(
        make_hosts: Any, one_host: Reference, processes: ProcessGroup, ros_env: dict[str, str], tmp_path: Path) -> None:
    hosts = make_hosts()
    hosts.limit()
    run = _two_hosts(hosts, processes, ros_env, tmp_path)
    stats = hosts.qdisc_stats()
    print('\n'.join(f'tbf {namespace}: {text}' for namespace, text in stats.items()))
    assert all('tbf' in text for text in stats.values()), stats       # the limit was there all along
    _assert_every_observation_once(run)
    _assert_same_exploration(run, one_host.result())
    _assert_nothing_dropped(run)


def test_a_5_s_partition_mid_exploration_is_waited_out(
        make_hosts: Any, one_host: Reference, processes: ProcessGroup, ros_env: dict[str, str], tmp_path: Path) -> None:
    hosts = make_hosts()
    window: dict[str, float] = {}

    def partition(explore: Any, log: Path) -> None:
        lines = lambda: len(log.read_text().splitlines()) if log.exists() else 0  # noqa: E731
        assert wait_until(lambda: lines() >= PARTITION_AT or explore.poll() is not None, RUN_LIMIT), \
            processes.output(explore)
        assert explore.poll() is None, processes.output(explore)
        hosts.set_link(False)
        window['down'], window['lines_down'] = time.monotonic(), lines()
        time.sleep(PARTITION)                  # the fault itself
        window['up'], window['lines_up'] = time.monotonic(), lines()
        hosts.set_link(True)

    run = _two_hosts(hosts, processes, ros_env, tmp_path, fault=partition)
    _assert_every_observation_once(run)
    _assert_same_exploration(run, one_host.result())
    _assert_nothing_dropped(run)
    print(f'partition: observation log {window["lines_down"]} -> {window["lines_up"]} lines while down; '
          f'{len(run.observations)} lines at the end')
