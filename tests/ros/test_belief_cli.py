"""`jointdep belief --watch` on a graph in a namespace of its own: a table per observation count, the end said once."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

from support import wait_until
from waits import wait_for_log

TABLE = re.compile(r'^belief after (\d+) observations', re.M)


@pytest.mark.parametrize('how', ['option', 'environment'])
def test_belief_watch_follows_a_namespaced_exploration_and_says_once_that_it_finished(
        how: str, processes, ros_namespace: str, tmp_path: Path) -> None:
    namespace = f'{ros_namespace}/belief_cli'
    env = dict(processes.env)
    args = ['jointdep', 'belief', '--watch', '--timeout', '120']
    if how == 'option':
        args += ['--namespace', namespace]
    else:
        env['ROS_NAMESPACE'] = namespace.lstrip('/')
    watch = processes.start(args, name='belief_watch', env=env)
    log = tmp_path / 'observations.jsonl'
    explore = processes.start(['jointdep', 'explore', '--world', 'pr2_cabinet', '--actions', '3', '--candidates', '300',
                               '--namespace', namespace, '--run-dir', str(tmp_path / 'run'), '--log', str(log)],
                              name='explore')
    assert wait_until(lambda: explore.poll() is not None, 600.0), processes.output(explore)
    assert explore.returncode == 0, processes.output(explore)
    wait_for_log(lambda: processes.output(watch),
                 rf'exploration finished: {re.escape(namespace)}/maxce_node did all its 3 steps')
    processes.stop(watch)
    output = processes.output(watch)
    assert watch.returncode == 0, output
    assert output.count('exploration finished') == 1, output
    counts = [int(n) for n in TABLE.findall(output)]
    assert counts == sorted(set(counts)), output                 # each observation count once, in order
    held = len(log.read_text().splitlines())
    assert counts[-1] == held, output                             # the last table is the final belief
    # the closing line comes after the final table
    assert output.rindex('exploration finished') > output.rindex(f'belief after {held} observations'), output
    assert 'Traceback' not in output, output


def test_belief_refuses_a_namespace_ros_would_refuse(ros_env) -> None:
    done = subprocess.run(['jointdep', 'belief', '--namespace', 'bad ns!'], capture_output=True, text=True,
                          timeout=60, env=ros_env)
    assert done.returncode == 2
    assert "'bad ns!' is not a ROS namespace" in done.stderr
    assert 'Traceback' not in done.stderr
