"""`jointdep replay`: the inference of a shipped exploration is reproduced from its sensor data and observations."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest
from rclpy.serialization import deserialize_message

from jointdep_msgs.msg import DependencyBelief, LockingObservation
from jointdep_ros.bag import BagReader

BAGS = Path(__file__).resolve().parents[2] / 'bags'


def _recorded(bag: Path) -> tuple[DependencyBelief, int]:
    """The last belief the recorded graph published, and the number of observations in the bag."""
    with BagReader(bag) as reader:
        beliefs = [deserialize_message(m.data, DependencyBelief) for m in reader.messages(['/jointdep/belief'])]
        observations = [deserialize_message(m.data, LockingObservation)
                        for m in reader.messages(['/jointdep/observations'])]
    return beliefs[-1], len(observations)


def test_replay_of_pr2_cabinet_explore_reaches_the_recorded_belief(tmp_path: Path, ros_env: dict[str, str]) -> None:
    bag = BAGS / 'pr2_cabinet_explore'
    out = tmp_path / 'belief.json'
    segments = tmp_path / 'SEG.json'
    run = subprocess.run(['jointdep', 'replay', str(bag), '--json', str(out), '--segments', str(segments),
                          '--run-dir', str(tmp_path / 'run')],
                         capture_output=True, text=True, timeout=300, env=dict(os.environ))
    assert run.returncode == 0, run.stdout + run.stderr
    recorded, observations = _recorded(bag)
    assert recorded.observations == observations  # the recorded graph took every observation
    replayed = json.loads(out.read_text())
    assert set(replayed) == {'joints', 'entropy_sum'}  # the format of `jointdep posterior --json`
    expected = {j.joint: dict(zip(j.candidates, j.probability)) for j in recorded.joints}
    assert {joint: set(p) for joint, p in replayed['joints'].items()} == {j: set(p) for j, p in expected.items()}
    for joint, posterior in expected.items():
        for candidate, probability in posterior.items():
            assert abs(replayed['joints'][joint][candidate] - probability) <= 0.02, (joint, candidate)
    assert abs(replayed['entropy_sum'] - recorded.entropy_sum) <= 0.05
    # the new belief_node logged every observation of the bag, and the table was printed
    assert len((tmp_path / 'run' / 'observations.jsonl').read_text().splitlines()) == observations
    assert f'belief after {observations} observations' in run.stdout
    assert 'largest probability difference' in run.stdout
    # the belief node's result is the core's posterior of the new log with the new segmentations
    log = tmp_path / 'run' / 'observations.jsonl'
    posterior = subprocess.run(['jointdep', 'posterior', '--world', str(tmp_path / 'run' / 'world.yaml'),
                                '--observations', str(log), '--segments', str(segments), '--json'],
                               capture_output=True, text=True, timeout=60)
    core = json.loads(posterior.stdout)
    for joint, shares in core['joints'].items():
        assert replayed['joints'][joint] == pytest.approx(shares, abs=1e-9)
    assert 'segments of key: borders (p >= 0.5) at' in run.stdout
