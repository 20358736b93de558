"""The human oracle reads its answers from a pipe in order, typed ahead or not, and stops when the pipe ends."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from sensor_msgs.msg import JointState

from jointdep_msgs.srv import QueryLockingState
from jointdep_node.processes import find_executable
from support import wait_until
from waits import publish_until_ready

ORACLE = str(find_executable('jointdep_ros', 'oracle_node'))
END = 'the input ended (EOF)'
STOPPING = f'{END}: no more questions can be answered; stopping (exit status 1)'


def test_human_oracle_answers_from_a_pipe_in_order_then_stops_once_it_ended(processes, ros_probe) -> None:
    proc = processes.start([ORACLE, '--ros-args', '-p', 'backend:=human'],
                           name='oracle_human', stdin=subprocess.PIPE)
    proc.stdin.write(b'l\nmaybe\nu\n')      # every answer typed ahead, one of them garbage, then the end
    proc.stdin.close()
    states = ros_probe.node.create_publisher(JointState, 'joint_states', 10)
    client = ros_probe.node.create_client(QueryLockingState, 'jointdep/oracle/query')
    assert client.wait_for_service(timeout_sec=30.0), processes.output(proc)
    ros_probe.responses_reach(client, 30.0)
    publish_until_ready(ros_probe, lambda: states.publish(JointState(name=['drawer', 'key'], position=[0.1, 1.5])),
                        'oracle_node')
    answers = [ros_probe.wait_future(client.call_async(QueryLockingState.Request(joint=joint)), 30.0)
               for joint in ('drawer', 'key', 'drawer')]
    assert [(a.success, a.locked) for a in answers[:2]] == [(True, True), (True, False)], processes.output(proc)
    assert not answers[2].success and answers[2].message == END
    assert wait_until(lambda: proc.poll() is not None, 30.0), processes.output(proc)
    output = processes.output(proc)
    assert proc.returncode == 1, output
    assert output.count(STOPPING) == 1, output
    assert "please answer exactly 'locked', 'l', 'unlocked' or 'u':" in output
    assert 'Traceback' not in output, output


def test_explore_with_answers_piped_in_uses_them_in_order_and_fails_when_they_end(ros_env, tmp_path: Path) -> None:
    log = tmp_path / 'observations.jsonl'
    done = subprocess.run(['jointdep', 'explore', '--world', 'pr2_cabinet', '--oracle', 'human', '--actions', '3',
                           '--candidates', '300',
                           '--run-dir', str(tmp_path / 'run'), '--log', str(log)],
                          input='l\nu\n', capture_output=True, text=True, timeout=600, env=ros_env)
    output = done.stdout + done.stderr
    assert done.returncode == 1, output
    assert output.count(STOPPING) == 1, output       # not once per question asked after the end
    assert 'oracle_node stopped (exit status 1)' in done.stderr, output
    assert 'correctly classified' not in output, output       # no result table from an unfinished exploration
    logged = [json.loads(line) for line in log.read_text().splitlines()]
    human = [entry['locked'] for entry in logged if entry['source'] == 'human']
    assert human == [True, False], logged
