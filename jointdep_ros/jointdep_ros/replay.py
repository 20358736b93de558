"""Offline re-inference: a bag's sensor streams and observations played into fresh cpd_node and belief_node.

No simulator and no maxce_node: the sensor topics and /jointdep/observations of the bag are
published in bag order with their recorded spacing (scaled by `rate`), the change-point node learns
the border profiles from the F/T stream again and the belief node, on a new log, takes the
observations again. Before each observation the playback waits until the new cpd_node has
published as many segmentations as the recording holds before that observation, so the
observations meet the same change points as in the recorded run (and the intermediate beliefs are
the recorded ones too). The bag's own /jointdep/segments and /jointdep/belief are not played: they
are what the replay is compared with.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from numpy.typing import NDArray
from rclpy.executors import ExternalShutdownException
from rclpy.serialization import deserialize_message

from jointdep_core.errors import JointdepError
from jointdep_core.segments import Segmentation
from jointdep_core.world import World, parse_world, world_to_yaml
from jointdep_msgs.msg import DependencyBelief, JointSegmentation
from jointdep_ros.bag.errors import BagError
from jointdep_ros.bag.player import BagPlayer
from jointdep_ros.bag.progress import PlayProgress
from jointdep_ros.bag.reader import BagMessage, BagReader, absolute_topic
from jointdep_ros.conversions import belief_from_msg, segmentation_from_msg
from jointdep_node import names
from jointdep_node.context import PrivateNode
from jointdep_node.processes import ProcessGroup
from jointdep_node.qos import BELIEF_HISTORY, sensor_qos, state_qos

__all__ = ['BELIEF', 'DEFAULT_RATE', 'OBSERVATIONS', 'SEGMENTS', 'SENSOR_TOPICS', 'WORLD_KEY', 'RecordedRun',
           'Replay', 'ReplayError', 'ReplayResult', 'describe', 'read_recorded', 'world_of_bag']

# What the new cpd_node reads (force_mode effort: the wrench projected on the joint, on joint_states); a
# bag's F/T stream is not played, nobody would read it.
SENSOR_TOPICS = (absolute_topic(names.JOINT_STATES),)
OBSERVATIONS, SEGMENTS, BELIEF = (absolute_topic(name) for name in (names.OBSERVATIONS, names.SEGMENTS, names.BELIEF))
# The metadata custom_data key holding the world's YAML text (written by tools/make_bags.py).
WORLD_KEY = 'jointdep.world'
# Playback speed. cpd_node (Python) takes the 1.1 kHz sensor streams at twice their speed without
# losing a sample on a busy 2-core machine (measured: every motion got all its F/T samples); at 3x
# and more its F/T queue overflows under load and the segments it learns differ.
DEFAULT_RATE = 2.0
PACKAGE = 'jointdep_ros'
_QUIET = 1.5          # s without a new segmentation or belief before the result is taken (> catch_up_time)
_PLAYER_DEPTH = 5000  # history of the sensor publishers, so a slow subscriber gets resent samples


class ReplayError(JointdepError):
    """A replay could not start or finish: no world, a node that failed, a timeout."""


@dataclass(frozen=True)
class RecordedRun:
    """What the recorded graph did: stamps (ns) of observations and segmentations, and its last results.

    `borders` holds the last recorded border probabilities per joint as they are in the bag (not
    checked against this version's bins, so a bag from another version still replays).
    """

    observation_stamps: tuple[int, ...]
    segment_stamps: tuple[int, ...]
    belief: DependencyBelief | None
    borders: dict[str, NDArray[np.float64]]

    def segments_before(self, stamp: int) -> int:
        """Segmentations the recording holds before bag time `stamp`."""
        return int(np.searchsorted(np.asarray(self.segment_stamps, dtype=np.int64), stamp, side='left'))


def read_recorded(bag: BagReader) -> RecordedRun:
    """Scan the observations, segmentations and beliefs of the bag; BagError if it is damaged."""
    if bag.problem is not None:
        raise bag.problem
    # stored name -> our name: a bag may store `jointdep/observations` without the leading slash
    wanted = {stored: topic for topic in (OBSERVATIONS, SEGMENTS, BELIEF) if (stored := bag.find(topic)) is not None}
    observations: list[int] = []
    segment_stamps: list[int] = []
    borders: dict[str, NDArray[np.float64]] = {}
    belief: DependencyBelief | None = None
    for message in bag.messages(wanted):
        topic = wanted[message.topic]
        if topic == OBSERVATIONS:
            observations.append(message.timestamp)
        elif topic == SEGMENTS:
            segment_stamps.append(message.timestamp)
            try:
                segmentation = deserialize_message(message.data, JointSegmentation)
            except (RuntimeError, ValueError, TypeError) as exc:
                raise BagError(f'{bag.path}: {SEGMENTS} at {message.timestamp}: unreadable message ({exc})') from exc
            borders[segmentation.joint] = np.asarray(segmentation.border_probability, dtype=np.float64)
        else:
            try:
                belief = deserialize_message(message.data, DependencyBelief)
            except (RuntimeError, ValueError, TypeError) as exc:
                raise BagError(f'{bag.path}: {BELIEF} at {message.timestamp}: unreadable message ({exc})') from exc
    return RecordedRun(tuple(observations), tuple(segment_stamps), belief, borders)


def world_of_bag(bag: BagReader) -> World:
    """The world stored in the bag's metadata (custom_data `jointdep.world`); ReplayError when there is none."""
    text = bag.custom_data.get(WORLD_KEY)
    source = f'{bag.path}: metadata custom_data {WORLD_KEY}'
    if text is None:
        raise ReplayError(f'{bag.path}: the metadata holds no world (custom_data {WORLD_KEY}); pass --world')
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ReplayError(f'{source}: not YAML: {exc}') from exc
    return parse_world(data, source)


@dataclass
class ReplayResult:
    """The belief the replayed nodes reached, their segmentations, and the recording to compare with."""

    belief: DependencyBelief
    segments: dict[str, Segmentation]
    recorded: RecordedRun
    played: int
    synced: bool
    warnings: list[str] = field(default_factory=list)

    @property
    def posteriors(self) -> dict[str, dict[str, float]]:
        """joint -> {master candidate or 'independent': probability}, as `jointdep posterior` gives it."""
        return belief_from_msg(self.belief)

    def belief_difference(self) -> float | None:
        """Largest |replayed - recorded| probability over every joint and candidate (None: nothing recorded)."""
        if self.recorded.belief is None:
            return None
        recorded = belief_from_msg(self.recorded.belief)
        replayed = self.posteriors
        worst = 0.0
        for joint in set(recorded) | set(replayed):
            mine, theirs = replayed.get(joint, {}), recorded.get(joint, {})
            if set(mine) != set(theirs):
                return math.inf  # different joints or candidates: not the same world
            for candidate, probability in theirs.items():
                worst = max(worst, abs(mine[candidate] - probability))
        return worst

    def segment_difference(self) -> dict[str, float]:
        """Per recorded joint: largest |replayed - recorded| border probability (inf if the bins differ)."""
        result = {}
        for joint, theirs in self.recorded.borders.items():
            mine = self.segments.get(joint)
            if mine is None or mine.border_probability.shape != theirs.shape:
                result[joint] = math.inf
            else:
                result[joint] = float(np.max(np.abs(mine.border_probability - theirs), initial=0.0))
        return result


class _Listener(PrivateNode):
    """The replay's own node: the player's publishers and subscriptions to the new nodes' results."""

    def __init__(self) -> None:
        super().__init__('jointdep_replay', enable_rosout=False, start_parameter_services=False)
        self.segments: list[JointSegmentation] = []
        self.beliefs: list[DependencyBelief] = []
        self.last_arrival = time.monotonic()
        self.node.create_subscription(JointSegmentation, SEGMENTS, self._on_segment, state_qos(64))
        self.node.create_subscription(DependencyBelief, BELIEF, self._on_belief, state_qos(BELIEF_HISTORY))
        self._thread = threading.Thread(target=self._spin, name='replay-spin', daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        try:
            self.executor.spin()
        except ExternalShutdownException:
            pass

    def _on_segment(self, msg: JointSegmentation) -> None:
        self.segments.append(msg)
        self.last_arrival = time.monotonic()

    def _on_belief(self, msg: DependencyBelief) -> None:
        self.beliefs.append(msg)
        self.last_arrival = time.monotonic()

    def close(self) -> None:
        """Stop spinning, destroy the node and shut its context down."""
        self.executor.shutdown(timeout_sec=2.0)
        super().close()
        self._thread.join(timeout=2.0)


class Replay:
    """Replays one bag through new cpd_node and belief_node processes; `run` returns the ReplayResult.

    `world` overrides the world stored in the bag; `run_dir` receives world.yaml, the nodes' logs
    and the new observation log; `use_changepoints=False` runs belief_node on the constant baseline
    without cpd_node. The nodes and this process use the ROS domain of the environment
    (ROS_DOMAIN_ID; `jointdep replay` picks a private one). `timeout` bounds the whole replay
    (default: the bag's duration / rate + 120 s), `sync_timeout` each wait for a segmentation.
    """

    def __init__(self, bag: Path | str, *, run_dir: Path, world: World | None = None, rate: float = DEFAULT_RATE,
                 use_changepoints: bool = True, timeout: float | None = None, sync_timeout: float = 10.0) -> None:
        if not (math.isfinite(rate) and rate > 0):
            raise ReplayError(f'replay: rate must be a positive number, got {rate}')
        if (timeout is not None and not timeout > 0) or not sync_timeout > 0:
            raise ReplayError(f'replay: timeouts must be > 0 s, got {timeout} and {sync_timeout}')
        self.bag = BagReader(bag)
        try:
            self.recorded = read_recorded(self.bag)
            self.world = world if world is not None else world_of_bag(self.bag)
        except BaseException:
            self.bag.close()
            raise
        self.topics = [stored for t in (*SENSOR_TOPICS, OBSERVATIONS) if (stored := self.bag.find(t)) is not None]
        if not self.topics:
            self.bag.close()
            raise ReplayError(f'{self.bag.path}: none of {", ".join((*SENSOR_TOPICS, OBSERVATIONS))} is in the '
                              f'bag; it has {", ".join(self.bag.topics) or "no topics"}')
        self.run_dir = run_dir
        self.rate = rate
        self.use_changepoints = use_changepoints
        self.timeout = timeout if timeout is not None else self.duration / rate + 120.0
        self.sync_timeout = sync_timeout
        self.graph = ProcessGroup(run_dir)
        self._listener: _Listener | None = None
        self._deadline = math.inf
        self._synced = use_changepoints and bool(self.recorded.segment_stamps)
        self._warnings: list[str] = []
        self._observation_index = 0

    @property
    def duration(self) -> float:
        """Seconds from the first to the last message of the bag."""
        return (self.bag.end_ns - self.bag.start_ns) / 1e9

    @property
    def observation_count(self) -> int:
        """Observations the bag holds."""
        return len(self.recorded.observation_stamps)

    # --- running -------------------------------------------------------------------------------
    def _start_nodes(self) -> None:
        self.run_dir.mkdir(parents=True, exist_ok=True)
        world_file = self.run_dir / 'world.yaml'
        world_file.write_text(world_to_yaml(self.world), encoding='utf-8')
        log = self.run_dir / 'observations.jsonl'
        if log.exists() and log.stat().st_size > 0:
            raise ReplayError(f'{log}: the run folder already holds an observation log; choose a new folder')
        try:
            if self.use_changepoints:
                self.graph.start_node(PACKAGE, 'cpd_node', {'world': str(world_file)})
            self.graph.start_node(PACKAGE, 'belief_node', {
                'world': str(world_file), 'log': str(log), 'use_changepoints': self.use_changepoints})
        except (JointdepError, LookupError, OSError) as exc:
            raise ReplayError(str(exc)) from exc

    def _check_nodes(self) -> None:
        for child in self.graph.exited():
            raise ReplayError(f'{child.name} stopped (exit status {child.process.returncode}) during the replay; '
                              f'its log {child.log}:\n{child.tail()}')
        if time.monotonic() > self._deadline:
            raise ReplayError(f'the replay of {self.bag.path} did not finish within {self.timeout:g} s; '
                              f'node logs in {self.run_dir}')

    def _wait(self, done: Callable[[], bool], timeout: float) -> bool:
        """Poll `done` (the listener spins in its own thread) while the nodes live; False after `timeout` s."""
        end = time.monotonic() + timeout
        while not done():
            self._check_nodes()
            if time.monotonic() >= end:
                return False
            time.sleep(0.01)
        return True

    def _ready(self, player: BagPlayer, listener: _Listener) -> None:
        """Wait until the new nodes subscribe to every played topic and belief_node has published its first belief.

        (cpd_node publishes its first segmentations when it hears the first joint state, i.e. once playing.)
        """
        if not self._wait(lambda: all(p.get_subscription_count() >= 1 for p in player.publishers.values())
                          and bool(listener.beliefs), 60.0):
            raise ReplayError('cpd_node and belief_node did not come up within 60 s; node logs in '
                              f'{self.run_dir}')

    def _before(self, listener: _Listener, message: BagMessage) -> None:
        """Hold an observation until the new cpd_node caught up with the recorded segmentations before it."""
        self._check_nodes()
        if absolute_topic(message.topic) != OBSERVATIONS:
            return
        index = self._observation_index
        self._observation_index += 1
        if not self._synced:
            return
        needed = self.recorded.segments_before(message.timestamp)
        if not self._wait(lambda: len(listener.segments) >= needed, self.sync_timeout):
            self._synced = False
            self._warnings.append(
                f'observation {index + 1}: the recording had {needed} segmentations before it, the replay only '
                f'{len(listener.segments)} after {self.sync_timeout:g} s; observations no longer wait')

    def _settle(self, listener: _Listener) -> DependencyBelief:
        """Wait for the last segmentations and the belief after every observation, then for quiet."""
        if self._synced:
            total = len(self.recorded.segment_stamps)
            if not self._wait(lambda: len(listener.segments) >= total, self.sync_timeout):
                self._warnings.append(f'the recording holds {total} segmentations, the replay published '
                                      f'{len(listener.segments)}')
        expected = (self.recorded.belief.observations if self.recorded.belief is not None
                    else self.observation_count)
        if not self._wait(lambda: bool(listener.beliefs) and listener.beliefs[-1].observations >= expected,
                          self.sync_timeout):
            self._warnings.append(f'belief_node took {listener.beliefs[-1].observations} observations, '
                                  f'expected {expected}')
        self._wait(lambda: time.monotonic() - listener.last_arrival >= _QUIET, 10.0 * _QUIET)
        return listener.beliefs[-1]

    def run(self, progress: Callable[[str], None] | None = None) -> ReplayResult:
        """Start the nodes, play the bag, return what they reached; the nodes are always stopped.

        `progress` gets a line at every tenth of the bag played (bag.progress.PlayProgress).
        """
        self._deadline = time.monotonic() + self.timeout
        try:
            self._start_nodes()
            listener = self._listener = _Listener()
            overrides = {topic: sensor_qos(_PLAYER_DEPTH) for topic in SENSOR_TOPICS}
            player = BagPlayer(listener.node, self.bag, rate=self.rate, topics=self.topics, qos_overrides=overrides)
            self._ready(player, listener)
            stats = player.play(before_message=lambda message: self._before(listener, message),
                                should_stop=lambda: time.monotonic() > self._deadline,
                                on_message=PlayProgress(player.start_ns, self.bag.end_ns, progress)
                                if progress is not None else None)
            if stats.stopped:
                self._check_nodes()
            if not player.wait_for_acknowledgements(timeout=10.0):
                self._warnings.append('not every played message was acknowledged by the nodes')
            belief = self._settle(listener)
            segments = {}
            for msg in listener.segments:
                segmentation = segmentation_from_msg(msg)
                segments[segmentation.joint] = segmentation
            return ReplayResult(belief, segments, self.recorded, stats.published, self._synced, list(self._warnings))
        finally:
            self.stop()

    def stop(self) -> None:
        """Stop the nodes and the listener, close the bag; safe to call twice."""
        self.graph.stop_all(timeout=10.0)
        if self._listener is not None:
            self._listener.close()
            self._listener = None
        self.bag.close()


def describe(result: ReplayResult) -> list[str]:
    """Lines comparing the replayed result with the recorded one."""
    lines = []
    difference = result.belief_difference()
    recorded = result.recorded.belief
    if recorded is None or difference is None:
        lines.append('the bag holds no /jointdep/belief to compare with')
    else:
        lines.append(f'recorded last belief (after {recorded.observations} observations, entropy sum '
                     f'{recorded.entropy_sum:.3f}): largest probability difference {difference:.4f}')
    differences = result.segment_difference()
    for joint, segmentation in result.segments.items():
        borders = ', '.join(_border_text(segmentation, run) for run in _border_runs(segmentation))
        line = f'segments of {joint}: borders (p >= 0.5) at {borders or "none"}'
        if joint in differences and math.isinf(differences[joint]):
            line += f'; the recorded ones have {result.recorded.borders[joint].size} bins, not {segmentation.bins}'
        elif joint in differences:
            line += f'; largest difference to the recorded border probabilities {differences[joint]:.4f}'
        lines.append(line)
    return lines


def _border_runs(segmentation: Segmentation) -> list[NDArray[np.intp]]:
    """The bins of each border: runs of adjacent bins with border probability >= 0.5 (one change point can
    spread over neighbouring bins)."""
    high = np.flatnonzero(segmentation.border_probability >= 0.5)
    return [run for run in np.split(high, np.flatnonzero(np.diff(high) > 1) + 1) if run.size]


def _border_text(segmentation: Segmentation, run: NDArray[np.intp]) -> str:
    """`1.614` for a one-bin border; `1.614 (1.597-1.632)` for one over several bins: the probability-weighted
    centre of its bins, then the centres of its first and last bin [rad | m]."""
    centres = segmentation.lower + (run + 0.5) * segmentation.bin_width
    weights = segmentation.border_probability[run]
    where = f'{float(np.sum(centres * weights) / np.sum(weights)):.3f}'
    return where if run.size == 1 else f'{where} ({centres[0]:.3f}-{centres[-1]:.3f})'
