"""A file that is not a bag is an error; bag play and replay say how far they are; the sweep bag's two borders."""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from jointdep_ros.bag.player import PlayedMessage
from jointdep_ros.bag.progress import PlayProgress
from jointdep_ros.bag.salvage import MCAP_MAGIC

BAGS = Path(__file__).resolve().parents[2] / 'bags'
SWEEP = BAGS / 'pr2_cabinet_sweep'
TENTHS = [f'{p} % of the bag' for p in range(10, 100, 10)]


def _jointdep(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(['jointdep', *args], capture_output=True, text=True, timeout=timeout, env=dict(os.environ))


def _not_a_bag(kind: str, path: Path) -> Path:
    rng = np.random.default_rng(7)
    if kind == 'random':
        path.write_bytes(rng.bytes(100))
    elif kind == 'magic_then_random':            # a record length far beyond the end of the file
        path.write_bytes(MCAP_MAGIC + rng.bytes(92))
    else:                                        # the first 100 bytes of a real bag: nothing readable in them
        path.write_bytes((SWEEP / 'pr2_cabinet_sweep.mcap').read_bytes()[:100])
    return path


@pytest.mark.parametrize('verb', ['info', 'play'])
@pytest.mark.parametrize('kind', ['random', 'magic_then_random', 'first_100_bytes_of_a_bag'])
def test_a_file_that_is_not_a_bag_is_an_error_naming_it(ros_env: dict[str, str], tmp_path: Path, kind: str,
                                                        verb: str) -> None:
    path = _not_a_bag(kind, tmp_path / f'{kind}.mcap')
    done = _jointdep('bag', verb, str(path))
    assert done.returncode == 1, done.stdout + done.stderr
    assert 'Traceback' not in done.stderr, done.stderr
    assert re.search(rf'^jointdep bag {verb}: {re.escape(str(path))}: (not a bag|cannot read the bag)',
                     done.stderr, re.MULTILINE), done.stderr
    assert 'Messages:' not in done.stdout and 'played' not in done.stdout


def test_bag_play_says_each_tenth_of_the_bag_it_played(ros_env: dict[str, str]) -> None:
    done = _jointdep('bag', 'play', str(SWEEP), '--rate', '20', '--namespace', ros_env['ROS_NAMESPACE'])
    assert done.returncode == 0, done.stdout + done.stderr
    lines = [line for line in done.stdout.splitlines() if line.startswith('played ') and '% of the bag' in line]
    assert [line.split(': ')[1].split(' (')[0] for line in lines] == TENTHS, done.stdout
    total = yaml.safe_load((SWEEP / 'metadata.yaml').read_text())['rosbag2_bagfile_information']['message_count']
    counts = [int(line.split()[1]) for line in lines]
    assert counts == sorted(counts) and counts[-1] < total
    assert f'played {total} messages in 1 pass(es)' in done.stdout


def test_replay_of_the_sweep_bag_reports_progress_and_the_two_key_borders_of_the_detent(ros_env: dict[str, str],
                                                                                        tmp_path: Path) -> None:
    """bags/README.md: two key borders, at the edges of the 1.27-1.62 rad detent, none for the drawer."""
    done = _jointdep('replay', str(SWEEP), '--run-dir', str(tmp_path / 'run'), timeout=300.0)
    assert done.returncode == 0, done.stdout + done.stderr
    assert [t for t in TENTHS if t in done.stdout] == TENTHS, done.stdout
    assert 'segments of drawer: borders (p >= 0.5) at none' in done.stdout
    key = re.search(r'^segments of key: borders \(p >= 0\.5\) at (.*)$', done.stdout, re.MULTILINE)
    assert key is not None, done.stdout
    borders = [float(text.split()[0]) for text in key[1].split(', ')]
    assert len(borders) == 2, key[0]
    np.testing.assert_allclose(borders, [1.27, 1.62], atol=0.03)


def _message(stamp: int) -> PlayedMessage:
    return PlayedMessage('/t', '/t', 'std_msgs/msg/String', stamp, b'', 0, 0.0)


def test_progress_lines_fall_on_tenths_of_bag_time_and_start_again_on_each_loop() -> None:
    lines: list[str] = []
    progress = PlayProgress(0, 1000, lines.append)
    for stamp in (0, 50, 100, 101, 450, 999, 1000):
        progress(_message(stamp))
    assert lines == ['played 3 messages: 10 % of the bag (0.0 of 0.0 s)',
                     'played 5 messages: 40 % of the bag (0.0 of 0.0 s)',
                     'played 6 messages: 90 % of the bag (0.0 of 0.0 s)']
    progress(_message(0))
    progress(_message(120))                      # the second pass counts from its own start
    assert lines[-1] == 'played 2 messages: 10 % of the bag (0.0 of 0.0 s)'
    quiet: list[str] = []
    single = PlayProgress(5, 5, quiet.append)    # one instant: no tenths to report
    single(_message(5))
    assert quiet == []
