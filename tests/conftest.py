"""Shared fixtures: an isolated ROS environment per test and processes that are always stopped."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from jointdep_node.processes import TRANSPORTS, restartable
from support import ProcessGroup, RosProbe, claim_domain, graph_namespace

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def ros_env(monkeypatch: pytest.MonkeyPatch, request: pytest.FixtureRequest) -> Iterator[dict[str, str]]:
    """A ROS_DOMAIN_ID on loopback that no other test on this machine holds (claim_domain), and a ROS_NAMESPACE
    no other graph uses (graph_namespace), also set here.

    The domain keeps the tests apart; the namespace keeps a test apart from a graph someone else started on
    the same domain id: `jointdep` verbs read ROS_NAMESPACE, and the `processes` and `ros_probe` fixtures
    move their nodes into it.

    Every process a test starts also prints the Python stack of each thread if it dies of a fatal
    signal (PYTHONFAULTHANDLER): one cpd_node stopped by SIGINT died of SIGSEGV once in 25 suites.
    A test marked `restarts` kills nodes and starts them again: its graph gets the transports that
    `jointdep explore --respawn` gives (processes.restartable).
    """
    domain, lock = claim_domain()
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    monkeypatch.setenv('ROS_NAMESPACE', graph_namespace())
    monkeypatch.setenv('PYTHONUNBUFFERED', '1')
    monkeypatch.setenv('PYTHONFAULTHANDLER', '1')
    if request.node.get_closest_marker('restarts') is not None:
        monkeypatch.setenv(TRANSPORTS, restartable(os.environ)[TRANSPORTS])
    try:
        yield dict(os.environ)
    finally:
        os.close(lock)


@pytest.fixture
def ros_namespace(ros_env: dict[str, str]) -> str:
    """This test's namespace (`/t...`): where its nodes, probes and `jointdep` verbs meet."""
    return ros_env['ROS_NAMESPACE']


@pytest.fixture
def processes(tmp_path: Path, ros_env: dict[str, str],
              request: pytest.FixtureRequest) -> Iterator[ProcessGroup]:
    """Processes on this test's ROS domain, nodes in its namespace; their logs are printed if the test fails."""
    group = ProcessGroup(tmp_path, ros_env)
    try:
        yield group
    finally:
        group.stop_all()
        report = getattr(request.node, 'rep_call', None)
        if report is not None and report.failed:
            for proc, log in group.procs:
                sys.stderr.write(f'\n--- {" ".join(proc.args)} (rc={proc.returncode})\n')
                sys.stderr.write(log.read_text(errors='replace')[-4000:])


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Iterator[None]:
    """Keep the call report on the item so fixtures can tell whether the test failed."""
    outcome = yield
    report = outcome.get_result()
    if report.when == 'call':
        item.rep_call = report  # type: ignore[attr-defined]


@pytest.fixture
def ros_probe(ros_env: dict[str, str], request: pytest.FixtureRequest) -> Iterator[RosProbe]:
    """A node in the test process, on the same random domain and in the same namespace as the test's processes."""
    probe = RosProbe('probe_' + ''.join(c if c.isalnum() else '_' for c in request.node.name)[:40],
                     ros_env['ROS_NAMESPACE'])
    try:
        yield probe
    finally:
        probe.close()
