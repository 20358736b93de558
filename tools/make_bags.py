"""Regenerate the shipped bags in bags/ from the simulator (`make bags`): one sweep and two explorations.

Each bag is recorded by `jointdep bag record` (zstd-compressed MCAP chunks, the world's YAML in the
metadata under custom_data `jointdep.world`, so `jointdep replay` needs nothing else) on a private
ROS domain, while either this script sweeps the fake PR2's joints through MoveJoints goals or
`jointdep explore` runs the whole node graph. Seeds are fixed (sensor noise 0, strategy 0), so a
new run makes the same motions, observations and beliefs; only the wall-clock stamps differ.
Bags are written to a temporary folder and moved into place when complete.

    python tools/make_bags.py [--out bags] [--only NAME ...]
"""

from __future__ import annotations

import argparse
import math
import os
import secrets
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from jointdep_node.processes import Child, ProcessGroup

WORLD_KEY = 'jointdep.world'
SENSOR_TOPICS = ('/joint_states', '/ft/r_gripper_motor')
MOVE_ACTION = '/fake_pr2/move_joints'
# The sweep: (targets, why). The key is 0 (drawer locked) at the start.
SWEEP: tuple[tuple[dict[str, float], str], ...] = (
    ({'drawer': 0.35}, 'pull the locked drawer (it does not move)'),
    ({'key': math.pi}, 'turn the key through its whole range, across the unlock detent'),
    ({'key': 0.0}, 'and back'),
    ({'key': 1.45}, 'into the unlock range'),
    ({'drawer': 0.35}, 'open the drawer fully'),
    ({'drawer': 0.0}, 'close it'),
    ({'key': 0.0}, 'lock it again'),
)


@dataclass(frozen=True)
class Exploration:
    """A shipped exploration bag: the world given to `jointdep explore` and its number of actions."""

    world: str
    actions: int


EXPLORATIONS = {
    'pr2_cabinet_explore': Exploration('pr2_cabinet', 30),
    'random_env_7_explore': Exploration('random_7', 30),
}
BAGS = ('pr2_cabinet_sweep', *EXPLORATIONS)


def _wait_for_output(child: Child, texts: Sequence[str], timeout: float) -> None:
    """Wait until the child has written every one of `texts`; RuntimeError when it exits or times out."""
    deadline = time.monotonic() + timeout
    while not all(text in child.output() for text in texts):
        if child.process.poll() is not None or time.monotonic() > deadline:
            raise RuntimeError(f'{child.args[0]} did not print {texts} (exit status {child.process.poll()}):\n'
                               f'{child.tail()}')
        time.sleep(0.05)


def _stop(processes: ProcessGroup, child: Child) -> None:
    """SIGINT (a recorder finishes its bag); RuntimeError with its log when it fails."""
    if processes.stop(child, timeout=20.0) != 0:
        raise RuntimeError(f'{child.args[0]} failed:\n{child.tail()}')


def _ros_env() -> dict[str, str]:
    """This environment on a private ROS domain over loopback (101-232: no test or demo uses them)."""
    return dict(os.environ, ROS_DOMAIN_ID=str(101 + secrets.randbelow(132)), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                PYTHONUNBUFFERED='1')


def _world_yaml(source: str) -> str:
    from jointdep_core.world import resolve_world, world_to_yaml

    return world_to_yaml(resolve_world(source))


def _record_args(out: Path, world_yaml: str, topics: Sequence[str] | None) -> list[str]:
    which = ['--topics', *topics] if topics else ['--all']
    return ['jointdep', 'bag', 'record', str(out), *which, '--zstd', '--custom-data', f'{WORLD_KEY}={world_yaml}']


def _sweep_goals(say: Callable[[str], None], env: dict[str, str]) -> None:
    """Send the SWEEP goals to the fake PR2 one after the other, in this process."""
    from rclpy.action import ActionClient

    from jointdep_msgs.action import MoveJoints
    from jointdep_node.context import PrivateNode

    own = PrivateNode('make_bags_sweep', domain_id=int(env['ROS_DOMAIN_ID']))

    def wait(future: object, timeout: float, what: str) -> object:
        try:
            return own.wait_future(future, timeout, what)
        except TimeoutError as exc:
            raise RuntimeError(f'sweep: {exc}') from exc

    try:
        client = ActionClient(own.node, MoveJoints, MOVE_ACTION)
        for _ in range(60):
            if client.wait_for_server(timeout_sec=0.5):
                break
        else:
            raise RuntimeError(f'sweep: {MOVE_ACTION} did not appear within 30 s')
        for targets, why in SWEEP:
            goal = MoveJoints.Goal(names=list(targets), positions=list(targets.values()), max_velocity=0.0)
            handle = wait(client.send_goal_async(goal), 10.0, 'goal acceptance')
            result = wait(handle.get_result_async(), 60.0, 'result').result  # type: ignore[attr-defined]
            say(f'  {why}: {targets} -> {"reached" if result.reached else "not reached"} '
                f'{[round(v, 4) for v in result.achieved]} {result.message}'.rstrip())
            own.spin(0.5)  # a still moment between motions, as after an exploration step
    finally:
        own.close()


def make_sweep(out: Path, work: Path, say: Callable[[str], None]) -> None:
    """The fake PR2 on pr2_cabinet, its sensor topics recorded while SWEEP runs."""
    env = _ros_env()
    processes = ProcessGroup(work, env)
    try:
        world_yaml = _world_yaml('pr2_cabinet')
        (work / 'world.yaml').write_text(world_yaml, encoding='utf-8')
        pr2 = processes.start_node('jointdep_sim', 'fake_pr2', {'world': str(work / 'world.yaml'), 'seed': 0})
        recorder = processes.start(_record_args(out, world_yaml, SENSOR_TOPICS), name='record')
        _wait_for_output(recorder, [f'recording {topic} ' for topic in SENSOR_TOPICS], 60.0)
        _wait_for_output(pr2, ['serving'], 60.0)
        _sweep_goals(say, env)
        _stop(processes, recorder)
        say('  ' + recorder.output().strip().splitlines()[-1])
    finally:
        processes.stop_all()


def make_exploration(out: Path, work: Path, exploration: Exploration, say: Callable[[str], None]) -> None:
    """`jointdep explore` (MaxCE, seed 0) with every topic of the graph recorded."""
    env = _ros_env()
    processes = ProcessGroup(work, env)
    try:
        recorder = processes.start(_record_args(out, _world_yaml(exploration.world), None), name='record')
        _wait_for_output(recorder, ['recording to'], 60.0)
        explore = subprocess.run(
            ['jointdep', 'explore', '--world', exploration.world, '--actions', str(exploration.actions),
             '--seed', '0', '--run-dir', str(work / 'explore'), '--json', str(work / 'explore.json')],
            env=env, capture_output=True, text=True, timeout=1800)
        (work / 'explore.log').write_text(explore.stdout + explore.stderr, encoding='utf-8')
        if explore.returncode != 0:
            raise RuntimeError(f'jointdep explore failed (exit status {explore.returncode}):\n'
                               f'{(explore.stdout + explore.stderr)[-3000:]}')
        say('  ' + next(line for line in reversed(explore.stdout.splitlines()) if 'correctly classified' in line))
        _stop(processes, recorder)
        say('  ' + recorder.output().strip().splitlines()[-1])
    finally:
        processes.stop_all()


def missing_samples(bag: Path) -> dict[str, tuple[int, int]]:
    """Per sensor topic: (samples missing, samples expected) from the gaps between consecutive header stamps.

    The fake PR2 stamps every sample with its simulated time: the wrench every 1 ms, the joint states
    every 10 ms while a joint moves and at most 100 ms apart while the robot idles (`jointdep explore`
    runs it with idle_state_rate 10 Hz); a longer gap means the recorder (or DDS on its way) lost samples.
    """
    from geometry_msgs.msg import WrenchStamped
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from jointdep_ros.bag import BagReader

    classes = {'/joint_states': JointState, '/ft/r_gripper_motor': WrenchStamped}
    stamps: dict[str, list[int]] = {topic: [] for topic in classes}
    with BagReader(bag) as reader:
        for message in reader.messages(list(classes)):
            stamp = deserialize_message(message.data, classes[message.topic]).header.stamp
            stamps[message.topic].append(stamp.sec * 1_000_000_000 + stamp.nanosec)
    longest = {'/joint_states': 100_000_000, '/ft/r_gripper_motor': 1_000_000}   # [ns]
    result = {}
    for topic, values in stamps.items():
        gaps = np.diff(np.sort(np.asarray(values, dtype=np.int64)))
        missing = int(np.maximum(0, np.round(gaps / longest[topic]) - 1).sum()) if gaps.size else 0
        result[topic] = (missing, len(values) + missing)
    return result


def _make(name: str, out: Path, keep_logs: Path | None, say: Callable[[str], None]) -> bool:
    """Make one bag in a scratch folder and move it to `out` when complete; False if it lost samples."""
    with tempfile.TemporaryDirectory(prefix=f'make-bags-{name}-') as scratch:
        work = Path(scratch)
        new = work / name
        try:
            if name in EXPLORATIONS:
                make_exploration(new, work, EXPLORATIONS[name], say)
            else:
                make_sweep(new, work, say)
        finally:
            if keep_logs is not None:
                shutil.copytree(work, keep_logs / name, dirs_exist_ok=True, ignore=shutil.ignore_patterns(name))
        lost = {topic: counts for topic, counts in missing_samples(new).items() if counts[0]}
        if lost:
            say('  the recording lost samples: ' + ', '.join(f'{topic} {missing} of {expected}'
                                                             for topic, (missing, expected) in lost.items()))
            return False
        target = out / name
        if target.exists():
            shutil.rmtree(target)
        shutil.move(str(new), str(target))
        return True


def main(argv: Sequence[str] | None = None) -> int:
    """Make the bags chosen (all by default) in `--out`; 0 when every one was made."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--out', type=Path, default=Path(__file__).resolve().parents[1] / 'bags',
                        help='folder of the bags (default: bags/ of the repository)')
    parser.add_argument('--only', nargs='+', choices=BAGS, default=list(BAGS), metavar='NAME',
                        help=f'make only these bags: {", ".join(BAGS)}')
    parser.add_argument('--keep-logs', type=Path, metavar='DIR', help='copy the node logs of every run to DIR')
    parser.add_argument('--attempts', type=int, default=5,
                        help='recordings per bag until one has every sensor sample (default 5)')
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'  # the sweep client runs in this process

    def say(text: str) -> None:
        print(text, flush=True)

    for name in args.only:
        started = time.monotonic()
        for attempt in range(1, args.attempts + 1):
            say(f'making {args.out / name}' + (f' (attempt {attempt})' if attempt > 1 else ''))
            try:
                if _make(name, args.out, args.keep_logs, say):
                    break
            except (RuntimeError, OSError, LookupError, subprocess.TimeoutExpired) as exc:
                print(f'make_bags: {name}: {exc}', file=sys.stderr, flush=True)
                return 1
        else:
            print(f'make_bags: {name}: {args.attempts} attempts lost sensor samples; run it on a less busy machine',
                  file=sys.stderr, flush=True)
            return 1
        target = args.out / name
        size = sum(f.stat().st_size for f in target.iterdir())
        say(f'  {target}: {size / 2**20:.2f} MiB in {time.monotonic() - started:.0f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
