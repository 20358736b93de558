"""belief_node: logs (fsynced) before it publishes, rejects bad observations, reloads its log, resets."""

from __future__ import annotations

import json
import signal
import subprocess

import numpy as np
import pytest
from std_srvs.srv import Trigger

from jointdep_core.belief import Belief
from jointdep_core.observations import Observation, read_observation_log
from jointdep_core.world import load_world
from jointdep_msgs.msg import DependencyBelief, LockingObservation
from jointdep_node.processes import find_executable
from jointdep_ros.conversions import belief_from_msg, observation_to_msg
from jointdep_node.qos import observation_qos, state_qos
from support import wait_until
from waits import publish_until

BELIEF_NODE = str(find_executable('jointdep_ros', 'belief_node'))
WORLD = load_world('pr2_cabinet')
OBSERVATIONS = [
    Observation(0, 'drawer', False, {'drawer': 0.0, 'key': 1.45}, 'sim'),
    Observation(1, 'drawer', True, {'drawer': 0.0, 'key': 3.0}, 'sim'),
    Observation(2, 'key', False, {'drawer': 0.0, 'key': 3.0}, 'sim'),
    Observation(3, 'drawer', True, {'drawer': 0.0, 'key': 0.2}, 'sim'),
]


class _Peer:
    """The probe's publisher of observations and its record of published beliefs."""

    def __init__(self, ros_probe, log) -> None:
        self.probe = ros_probe
        self.log = log
        self.beliefs: list[DependencyBelief] = []
        self.lines_when_published: list[tuple[int, int]] = []
        self.pub = ros_probe.node.create_publisher(LockingObservation, 'jointdep/observations', observation_qos())
        ros_probe.node.create_subscription(DependencyBelief, 'jointdep/belief', self._on_belief, state_qos())

    def _on_belief(self, msg: DependencyBelief) -> None:
        lines = len(self.log.read_text().splitlines()) if self.log.exists() else 0
        self.lines_when_published.append((msg.observations, lines))
        self.beliefs.append(msg)

    def send(self, msg: LockingObservation, count: int) -> DependencyBelief:
        """Publish `msg` (observations are volatile) until belief_node has published a belief of `count`."""
        publish_until(self.probe, lambda: self.pub.publish(msg),
                      lambda: any(b.observations == count for b in self.beliefs))
        return self.wait_for(count)

    def wait_for(self, count: int, timeout: float = 20.0) -> DependencyBelief:
        assert self.probe.spin_until(lambda: any(b.observations == count for b in self.beliefs), timeout), \
            [b.observations for b in self.beliefs]
        return [b for b in self.beliefs if b.observations == count][-1]


def _start(processes, log):
    return processes.start([BELIEF_NODE, '--ros-args', '-p', f'log:={log}', '-p', 'use_changepoints:=false'],
                           name='belief_node')


def test_belief_node_logs_before_publishing_and_matches_the_core(processes, ros_probe, tmp_path) -> None:
    log = tmp_path / 'obs.jsonl'
    _start(processes, log)
    peer = _Peer(ros_probe, log)
    peer.wait_for(0)
    for count, observation in enumerate(OBSERVATIONS, start=1):
        peer.send(observation_to_msg(observation), count)
    final = peer.wait_for(len(OBSERVATIONS))
    # every published belief was conditioned only on observations already in the log
    assert all(lines >= count for count, lines in peer.lines_when_published)
    assert read_observation_log(log).observations == tuple(OBSERVATIONS)
    expected = Belief(WORLD, use_changepoints=False)
    expected.extend(OBSERVATIONS)
    published = belief_from_msg(final)
    for joint, posterior in expected.posteriors().items():
        for candidate, probability in posterior.items():
            np.testing.assert_allclose(published[joint][candidate], probability, rtol=0, atol=1e-12)
    np.testing.assert_allclose(final.entropy_sum, expected.entropy_sum(), atol=1e-12)


def test_bad_observations_are_rejected_and_leave_the_belief_alone(processes, ros_probe, tmp_path) -> None:
    log = tmp_path / 'obs.jsonl'
    proc = _start(processes, log)
    peer = _Peer(ros_probe, log)
    peer.wait_for(0)
    assert ros_probe.spin_until(lambda: peer.pub.get_subscription_count() > 0, 20.0)
    peer.pub.publish(LockingObservation(step=0, joint='door', names=['drawer', 'key'], positions=[0.0, 1.0]))
    peer.pub.publish(LockingObservation(step=0, joint='drawer', names=['drawer', 'key'], positions=[0.0]))
    peer.send(observation_to_msg(OBSERVATIONS[0]), 1)
    assert [b.observations for b in peer.beliefs] == [0, 1]
    assert read_observation_log(log).observations == (OBSERVATIONS[0],)
    output = processes.output(proc)
    assert "jointdep/observations: rejected: joint 'door' is not a joint of this world" in output
    assert proc.poll() is None


@pytest.mark.restarts
def test_restarted_belief_node_republishes_the_same_belief_and_logs_nothing_twice(
        processes, ros_probe, tmp_path) -> None:
    log = tmp_path / 'obs.jsonl'
    first = _start(processes, log)
    peer = _Peer(ros_probe, log)
    for count, observation in enumerate(OBSERVATIONS[:3], start=1):
        peer.send(observation_to_msg(observation), count)
    before = peer.wait_for(3)
    first.send_signal(signal.SIGKILL)
    assert wait_until(lambda: first.poll() is not None, 10.0)
    peer.beliefs.clear()
    _start(processes, log)
    after = peer.wait_for(3)
    assert belief_from_msg(after) == belief_from_msg(before)
    assert after.entropy_sum == before.entropy_sum
    # observations sent again reach the new node and are not logged twice
    peer.send(observation_to_msg(OBSERVATIONS[2]), 3)
    peer.send(observation_to_msg(OBSERVATIONS[3]), 4)
    assert read_observation_log(log).observations == tuple(OBSERVATIONS)


def test_a_partly_written_last_line_is_cut_on_restart(processes, ros_probe, tmp_path) -> None:
    log = tmp_path / 'obs.jsonl'
    log.write_text(OBSERVATIONS[0].to_json() + '\n' + OBSERVATIONS[1].to_json()[:17])
    proc = _start(processes, log)
    peer = _Peer(ros_probe, log)
    peer.wait_for(1)
    peer.send(observation_to_msg(OBSERVATIONS[1]), 2)
    assert read_observation_log(log).observations == tuple(OBSERVATIONS[:2])
    assert 'last line cut short after 17 bytes' in processes.output(proc)


def test_reset_starts_a_new_log(processes, ros_probe, tmp_path) -> None:
    log = tmp_path / 'obs.jsonl'
    _start(processes, log)
    peer = _Peer(ros_probe, log)
    peer.send(observation_to_msg(OBSERVATIONS[0]), 1)
    client = ros_probe.node.create_client(Trigger, 'jointdep/reset')
    assert client.wait_for_service(timeout_sec=10.0)
    peer.beliefs.clear()
    answer = ros_probe.wait_future(client.call_async(Trigger.Request()), 10.0)
    assert answer.success, answer.message
    assert peer.wait_for(0).observations == 0
    archived = tmp_path / 'obs.1.jsonl'
    assert answer.message == f'new log {log} (epoch 1); the old one is {archived}'
    assert [json.loads(line)['step'] for line in archived.read_text().splitlines()] == [0]
    assert log.read_text() == ''


def test_jointdep_belief_prints_the_published_belief_as_a_table(processes, ros_probe, tmp_path) -> None:
    log = tmp_path / 'obs.jsonl'
    log.write_text(''.join(o.to_json() + '\n' for o in OBSERVATIONS))
    _start(processes, log)
    done = subprocess.run(['jointdep', 'belief', '--timeout', '30'], capture_output=True, text=True, timeout=60,
                          env=processes.env)
    assert done.returncode == 0, done.stderr
    expected = Belief(WORLD, use_changepoints=False)
    expected.extend(OBSERVATIONS)
    lines = done.stdout.splitlines()
    assert lines[0].startswith(f'belief after {len(OBSERVATIONS)} observations')
    drawer = lines[2].split()
    assert drawer[0] == 'drawer' and drawer[1] == '-'
    assert float(drawer[2]) == pytest.approx(expected.posterior('drawer')['key'], abs=5e-4)


def test_jointdep_belief_without_a_belief_node_says_so(ros_namespace) -> None:
    done = subprocess.run(['jointdep', 'belief', '--timeout', '1'], capture_output=True, text=True, timeout=60)
    assert done.returncode == 1
    assert f'nothing on {ros_namespace}/jointdep/belief/latest within 1 s' in done.stderr


def test_belief_node_writes_its_rejections_per_kind_at_exit(processes, ros_probe, tmp_path) -> None:
    log = tmp_path / 'obs.jsonl'
    proc = _start(processes, log)
    peer = _Peer(ros_probe, log)
    peer.send(observation_to_msg(OBSERVATIONS[0]), 1)      # belief_node hears this publisher from here on
    bad = [LockingObservation(step=1, joint='lid', locked=True, names=['drawer', 'key'], positions=[0.0, 0.0]),
           LockingObservation(step=2, joint='drawer', locked=True, names=['drawer', 'lid'], positions=[0.0, 0.0]),
           LockingObservation(step=3, joint='drawer', locked=True, names=['drawer'], positions=[0.0, 0.0])]
    for msg in bad:
        peer.pub.publish(msg)
    peer.send(observation_to_msg(OBSERVATIONS[1]), 2)      # published after the bad ones: they arrived before it
    assert processes.stop(proc) == 0
    output = processes.output(proc)
    line = next((line for line in output.splitlines() if 'rejected inputs at exit:' in line), output)
    assert line.endswith('rejected inputs at exit: length_mismatch 1, unknown_name 2'), line


def test_an_observation_published_twice_is_taken_once_and_one_of_another_index_is_another(
        processes, ros_probe, tmp_path) -> None:
    log = tmp_path / 'obs.jsonl'
    _start(processes, log)
    peer = _Peer(ros_probe, log)
    # the failed motion and the query answer of one step: same step, joint and exploration, told apart by index
    motion = Observation(1, 'drawer', True, {'drawer': 0.0, 'key': 0.2}, 'sim', 'x1', index=0)
    query = Observation(1, 'drawer', True, {'drawer': 0.0, 'key': 0.3}, 'sim', 'x1', index=1)
    peer.send(observation_to_msg(motion), 1)        # published until taken: maybe several times already
    for _ in range(3):
        peer.pub.publish(observation_to_msg(motion))
    peer.send(observation_to_msg(query), 2)          # one reliable publisher: the copies arrived before it
    latest: list[DependencyBelief] = []
    ros_probe.node.create_subscription(DependencyBelief, 'jointdep/belief/latest', latest.append, state_qos())
    assert ros_probe.spin_until(lambda: bool(latest), 20.0)
    assert latest[-1].observations == 2 and latest[-1].revision == max(b.revision for b in peer.beliefs)
    assert max(b.observations for b in peer.beliefs) == 2
    assert read_observation_log(log).observations == (motion, query)
