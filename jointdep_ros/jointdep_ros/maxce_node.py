"""The explorer: choose (target, queried joint) with the core strategy, move there, ask the oracle, publish."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from rclpy.action import ActionClient
from rclpy.node import Node
from rclpy.task import Future
from sensor_msgs.msg import JointState

from jointdep_core.belief import Belief, BeliefError
from jointdep_core.observations import Observation, failed_motion_observation, sweep_observation
from jointdep_core.segments import Segmentation
from jointdep_core.strategies import OBJECTIVES, STRATEGIES, Action, choose_action
from jointdep_core.world import World, load_world
from jointdep_msgs.action import MoveJoints
from jointdep_msgs.msg import DependencyBelief, ExplorationAction, JointSegmentation, LockingObservation
from jointdep_msgs.srv import QueryLockingState
from jointdep_ros.conversions import (belief_from_msg, observation_to_msg, same_segmentation,
                                      segmentation_from_msg)
from jointdep_ros.errors import ConversionError
from jointdep_ros.parameters import (Spec, at_least, declare_all, integer_at_least, non_empty, one_of, positive,
                                     topic_name)
from jointdep_ros.qos import ACTION_HISTORY, latest_qos, observation_qos, state_qos
from jointdep_ros.spinning import StopNode, spin_node

__all__ = ['PARAMETERS', 'MaxceNode', 'main']

ACTION = '/jointdep/action'
OBSERVATIONS = '/jointdep/observations'
SEGMENTS = '/jointdep/segments'
BELIEF = '/jointdep/belief'
ORACLE = '/jointdep/oracle/query'
SYNC_TOLERANCE = 1e-9
REACHED, BLOCKED, ABORTED = 'reached', 'blocked', 'aborted'


@dataclass
class _Step:
    """What the current step has done so far."""

    number: int
    start: dict[str, float] | None = None
    samples: dict[str, int] | None = None
    action: Action | None = None
    chosen_at: float = 0.0
    deadline: float = 0.0
    goal: Future | None = None
    result: Future | None = None
    query: Future | None = None
    attempts: int = 0
    retry_at: float = 0.0


@dataclass
class _SweepLeg:
    """One motion of the initial sweep: a joint to its upper limit (`first`), or back to where it started."""

    joint: str
    target: float
    first: bool


# Every parameter of the node, with its default and check (config/*.yaml and the launch file use these).
PARAMETERS: dict[str, Spec] = {
        'world': Spec('pr2_cabinet', 'built-in world name or world YAML file', non_empty, read_only=True),
        'strategy': Spec('maxce', 'maxce | entropy | random', one_of(*STRATEGIES)),
        'objective': Spec('kl', 'maxce objective: kl (expected KL) | cross_entropy (literal eq. 1)',
                          one_of(*OBJECTIVES)),
        'use_changepoints': Spec(True, 'use /jointdep/segments (must match belief_node)', read_only=True),
        'alpha_unlocked': Spec(0.1, 'Dirichlet parameter, unlocked (must match belief_node)', positive,
                               read_only=True),
        'alpha_locked': Spec(0.1, 'Dirichlet parameter, locked (must match belief_node)', positive,
                             read_only=True),
        'max_actions': Spec(30, 'number of exploration steps', integer_at_least(1)),
        'candidates': Spec(4000, 'candidate configurations scored per step', integer_at_least(1)),
        'seed': Spec(0, 'seed of the candidate and tie-breaking generator', integer_at_least(0), read_only=True),
        'move_action': Spec('/fake_pr2/move_joints', 'MoveJoints action server', topic_name, read_only=True),
        'joint_states_topic': Spec('/joint_states', 'current configuration', topic_name, read_only=True),
        'max_velocity': Spec(0.0, 'speed limit sent with every goal; 0 = the server default', at_least(0.0)),
        'motion_timeout': Spec(60.0, 'seconds before a motion goal is cancelled', positive),
        'oracle_timeout': Spec(10.0, 'seconds to wait for one oracle answer', positive),
        'oracle_attempts': Spec(3, 'oracle calls per step before the step is skipped', integer_at_least(1)),
        'server_wait': Spec(60.0, 'seconds to wait for the action server, the oracle and joint states',
                            positive),
        'belief_wait_warning': Spec(10.0, 'seconds of waiting for belief_node before warning', positive),
        'exit_when_done': Spec(True, 'stop the node after max_actions steps'),
        'initial_sweep': Spec(True, 'before the first action, sweep every joint to its upper limit and back '
                              '(F/T profiles for cpd_node, and whether each joint moves at the start)', read_only=True),
        'source': Spec('sim', 'source written into the observations (sim, human, ...)', non_empty),
        'segments_wait': Spec(3.0, 'seconds to wait after a motion for its segmentation from cpd_node (0: do not wait)',
                          at_least(0.0)),
    'tick': Spec(0.01, 'period of the state-machine timer [s]', positive, read_only=True),
}

class MaxceNode(Node):
    """A state machine driven by a timer: sync with the published belief, choose, move, query, publish."""

    def __init__(self) -> None:
        super().__init__('maxce_node')
        params = declare_all(self, PARAMETERS)
        self.world: World = load_world(params['world'])
        self._belief = Belief(self.world, use_changepoints=bool(params['use_changepoints']),
                              alpha=(float(params['alpha_unlocked']), float(params['alpha_locked'])))
        self._segmentations: dict[str, Segmentation] = {}
        self._awaiting: dict[str, int] = {}
        self._awaiting_until = 0.0
        self._rng = np.random.default_rng(int(params['seed']))
        self._published: DependencyBelief | None = None
        self._config: dict[str, float] = {}
        self.rejected = 0
        self._state = 'waiting_servers'
        self._since = time.monotonic()
        self._last_note = self._since
        self._step = _Step(0)
        self._sweep: list[_SweepLeg] = []
        self._sweep_pending = bool(params['initial_sweep'])
        self._move_name = str(params['move_action'])
        self._move = ActionClient(self, MoveJoints, self._move_name)
        self._oracle = self.create_client(QueryLockingState, ORACLE)
        self._action_pub = self.create_publisher(ExplorationAction, ACTION, state_qos(ACTION_HISTORY))
        self._observation_pub = self.create_publisher(LockingObservation, OBSERVATIONS, observation_qos())
        self.create_subscription(JointState, params['joint_states_topic'], self._on_joint_state, latest_qos())
        self.create_subscription(JointSegmentation, SEGMENTS, self._on_segmentation, state_qos(64))
        self.create_subscription(DependencyBelief, BELIEF, self._on_belief, state_qos())
        self.create_timer(float(params['tick']), self._advance)
        self.get_logger().info(f"exploring {self.world.name} with {params['strategy']} for "
                               f"{params['max_actions']} actions (seed {params['seed']})")

    # --- inputs --------------------------------------------------------------------------------
    def _param(self, name: str) -> Any:
        return self.get_parameter(name).value

    def _on_joint_state(self, msg: JointState) -> None:
        if len(msg.name) != len(msg.position):
            self.rejected += 1
            return
        for name, position in zip(msg.name, msg.position):
            if name in self.world.names and math.isfinite(position):
                self._config[name] = float(position)

    def _on_segmentation(self, msg: JointSegmentation) -> None:
        if not self._belief.use_changepoints:
            return
        try:
            segmentation = segmentation_from_msg(msg)
            self._belief.index(segmentation.joint)
        except (ConversionError, BeliefError) as exc:
            self.rejected += 1
            self.get_logger().warning(f'segmentation rejected: {exc}', throttle_duration_sec=5.0)
            return
        if self._awaiting.get(segmentation.joint, segmentation.samples) < segmentation.samples:
            del self._awaiting[segmentation.joint]
        if not same_segmentation(self._segmentations.get(segmentation.joint), segmentation):
            self._segmentations[segmentation.joint] = segmentation
            self._belief.set_segmentation(segmentation)
        self._advance()

    def _on_belief(self, msg: DependencyBelief) -> None:
        self._published = msg
        self._advance()

    # --- the state machine ---------------------------------------------------------------------
    def _enter(self, state: str) -> None:
        self._state = state
        self._since = self._last_note = time.monotonic()

    def _advance(self) -> None:
        handler = getattr(self, f'_do_{self._state}')
        handler()

    def _do_waiting_servers(self) -> None:
        missing = [what for what, ready in (
            (f'action server {self._move_name}', self._move.server_is_ready()),
            (f'service {ORACLE}', self._oracle.service_is_ready()),
            ('joint states of ' + ', '.join(n for n in self.world.names if n not in self._config),
             all(n in self._config for n in self.world.names)),
        ) if not ready]
        now = time.monotonic()
        if not missing:
            self.get_logger().info('action server, oracle and joint states are there')
            self._enter('syncing')
            return
        waited = now - self._since
        if waited > float(self._param('server_wait')):
            raise StopNode(1, f'gave up after {waited:.0f} s waiting for {"; ".join(missing)}')
        if now - self._last_note >= 5.0:
            self._last_note = now
            self.get_logger().info(f'waiting for {"; ".join(missing)} ({waited:.0f} s of '
                                   f'{float(self._param("server_wait")):.0f} s)')

    def _synced(self) -> tuple[bool, str]:
        """Whether the published belief is exactly the one this node would choose with."""
        msg = self._published
        count = len(self._belief.observations)
        if self._awaiting and time.monotonic() < self._awaiting_until:
            return False, f'waiting for the segmentation of {", ".join(self._awaiting)} after its motion'
        self._awaiting.clear()
        if msg is None:
            return False, 'no belief published yet'
        if msg.observations != count:
            return False, f'published belief has {msg.observations} observations, expected {count}'
        try:
            published = belief_from_msg(msg)
        except ConversionError as exc:
            return False, str(exc)
        mine = self._belief.posteriors()
        if set(published) != set(mine):
            return False, f'published belief is about {", ".join(published)}, not {", ".join(mine)}'
        gap = max(abs(published[j].get(c, math.inf) - p) for j, row in mine.items() for c, p in row.items())
        if gap > SYNC_TOLERANCE:
            return False, f'published belief differs by up to {gap:.3g} (segments still arriving?)'
        return True, ''

    def _do_syncing(self) -> None:
        synced, reason = self._synced()
        if synced and self._sweep_pending:
            self._sweep_pending = False
            if not self._belief.observations:  # a restarted explorer continuing a log has swept already
                self._start_sweep()
                return
        if synced and self._step.number < int(self._param('max_actions')):
            self._enter('choosing')
            self._advance()
            return
        if synced:
            self.get_logger().info(f'exploration finished after {self._step.number} steps')
            if bool(self._param('exit_when_done')):
                raise StopNode(0, 'exploration finished')
            self._enter('done')
            return
        now = time.monotonic()
        if now - self._last_note >= float(self._param('belief_wait_warning')):
            self._last_note = now
            self.get_logger().warning(f'waiting for belief_node: {reason}')

    def _do_choosing(self) -> None:
        step = self._step
        action = choose_action(self._belief, self._config, strategy=str(self._param('strategy')), rng=self._rng,
                               candidates=int(self._param('candidates')), objective=str(self._param('objective')))
        step.action, step.chosen_at, step.start = action, time.monotonic(), dict(self._config)
        step.samples = {name: seg.samples for name, seg in self._segmentations.items()}
        msg = ExplorationAction(step=step.number, strategy=str(self._param('strategy')),
                                names=list(action.target), target=list(action.target.values()),
                                query_joint=action.query_joint, score=float(action.score))
        msg.header.stamp = self.get_clock().now().to_msg()
        self._action_pub.publish(msg)
        self.get_logger().info(
            f'step {step.number}: move {", ".join(f"{n} to {action.target[n]:.4f}" for n in action.moved) or "nothing"}'
            f', query {action.query_joint} (score {action.score:.4f})')
        if not action.moved:
            self._enter('querying')
            self._advance()
            return
        goal = MoveJoints.Goal(names=list(action.moved), positions=[action.target[n] for n in action.moved],
                               max_velocity=float(self._param('max_velocity')))
        step.goal = self._move.send_goal_async(goal)
        step.deadline = time.monotonic() + float(self._param('motion_timeout'))
        self._enter('moving')

    def _do_moving(self) -> None:
        step = self._step
        outcome = self._motion_outcome(step, f'step {step.number}')
        if outcome is None:
            return
        if outcome == BLOCKED and step.action is not None and len(step.action.moved) == 1 and step.start is not None:
            # a one-joint motion that failed shows that joint locked where it started (as the batch experiment does)
            self._publish_observation(failed_motion_observation(
                step.number, step.action.moved[0], {name: step.start[name] for name in self.world.names}))
        self._enter('querying')
        self._advance()

    # --- the initial sweep -----------------------------------------------------------------------
    def _start_sweep(self) -> None:
        """Queue every joint to its upper limit and back to its start, in world order."""
        self._sweep = []
        for joint in self.world.joints:
            self._sweep += [_SweepLeg(joint.name, joint.upper, True),
                            _SweepLeg(joint.name, self._config[joint.name], False)]
        self.get_logger().info(f'initial sweep of {", ".join(self.world.names)}')
        self._enter('sweeping')
        self._send_sweep_leg()

    def _send_sweep_leg(self) -> None:
        leg, step = self._sweep[0], self._step
        step.start = dict(self._config)
        step.samples = {name: seg.samples for name, seg in self._segmentations.items()}
        goal = MoveJoints.Goal(names=[leg.joint], positions=[leg.target],
                               max_velocity=float(self._param('max_velocity')))
        step.goal, step.result = self._move.send_goal_async(goal), None
        step.deadline = time.monotonic() + float(self._param('motion_timeout'))

    def _do_sweeping(self) -> None:
        step, leg = self._step, self._sweep[0]
        outcome = self._motion_outcome(step, f'sweep of {leg.joint}')
        if outcome is None:
            return
        self._sweep.pop(0)
        if leg.first and outcome != ABORTED and step.start is not None:
            start = {name: step.start[name] for name in self.world.names}
            self._publish_observation(sweep_observation(leg.joint, outcome == REACHED, start))
            self.get_logger().info(f'sweep: {leg.joint} {"moves" if outcome == REACHED else "is locked"} at the start')
        if leg.first and outcome != REACHED:
            self._sweep.pop(0)  # it did not get away: nothing to bring back
        self._await_segments(step, dict(self._config))
        if self._sweep:
            self._send_sweep_leg()
            return
        self._step = _Step(0)
        self._enter('syncing')

    def _motion_outcome(self, step: _Step, what: str) -> str | None:
        """REACHED, BLOCKED (the server could not reach the target) or ABORTED (rejected, timed out,
        no result: no evidence either way) for the goal in flight; None while it runs."""
        if time.monotonic() > step.deadline:
            self.get_logger().warning(f'{what}: not finished after {float(self._param("motion_timeout")):g} s; '
                                      'cancelling it')
            if step.goal is not None and step.goal.done() and step.goal.result() is not None:
                step.goal.result().cancel_goal_async()
            return ABORTED
        if step.result is None:
            if step.goal is None or not step.goal.done():
                return None
            handle = step.goal.result()
            if handle is None or not handle.accepted:
                self.get_logger().warning(f'{what}: motion goal rejected')
                return ABORTED
            step.result = handle.get_result_async()
        if not step.result.done():
            return None
        wrapped = step.result.result()
        result = wrapped.result if wrapped is not None else None
        if result is None:
            return ABORTED
        if not result.reached:
            self.get_logger().info(f'{what}: target not reached' + (f' ({result.message})' if result.message else ''))
        return REACHED if result.reached else BLOCKED

    def _do_querying(self) -> None:
        step = self._step
        now = time.monotonic()
        if step.query is None:
            if now < step.retry_at:
                return
            step.attempts += 1
            step.query = self._oracle.call_async(QueryLockingState.Request(joint=step.action.query_joint))
            step.deadline = now + float(self._param('oracle_timeout'))
            return
        if not step.query.done():
            if now <= step.deadline:
                return
            self._oracle.remove_pending_request(step.query)
            self._oracle_failed(f'no answer within {float(self._param("oracle_timeout")):g} s')
            return
        answer = step.query.result()
        if answer is None or not answer.success:
            self._oracle_failed(answer.message if answer is not None else 'the call failed')
            return
        self._observe(answer)

    def _oracle_failed(self, reason: str) -> None:
        step = self._step
        attempts = int(self._param('oracle_attempts'))
        step.query = None
        if step.attempts < attempts:
            self.get_logger().warning(f'step {step.number}: oracle attempt {step.attempts} of {attempts} failed: '
                                      f'{reason}; asking again')
            step.retry_at = time.monotonic() + 1.0
            return
        self.get_logger().error(f'step {step.number}: skipped, the oracle did not answer after {attempts} '
                                f'attempts ({reason}); no observation is published')
        self._next_step()

    def _observe(self, answer: QueryLockingState.Response) -> None:
        step = self._step
        positions = dict(self._config)
        if len(answer.names) == len(answer.positions):
            positions.update({n: float(p) for n, p in zip(answer.names, answer.positions)
                              if n in self.world.names and math.isfinite(p)})
        configuration = {name: positions[name] for name in self.world.names}
        observation = Observation(step.number, step.action.query_joint, bool(answer.locked), configuration,
                                  str(self._param('source')))
        self._await_segments(step, configuration)
        self._publish_observation(observation)
        self.get_logger().info(
            f'step {step.number}: {observation.joint} is {"locked" if observation.locked else "unlocked"}; '
            f'observation published {time.monotonic() - step.chosen_at:.3f} s after the action was chosen')
        self._next_step()

    def _publish_observation(self, observation: Observation) -> None:
        self._belief.add(observation)
        self._observation_pub.publish(observation_to_msg(observation, self.get_clock().now().to_msg()))

    def _await_segments(self, step: _Step, reached: dict[str, float]) -> None:
        """Before the next choice, wait for cpd_node's update of every joint that moved more than two bins."""
        wait = float(self._param('segments_wait'))
        if not self._belief.use_changepoints or wait <= 0.0 or step.start is None or step.samples is None:
            return
        for name in self.world.names:
            if abs(reached[name] - step.start[name]) <= 2.0 * self._belief.segmentation(name).bin_width:
                continue
            before = step.samples.get(name, 0)
            current = self._segmentations[name].samples if name in self._segmentations else 0
            if current <= before:
                self._awaiting[name] = before
        self._awaiting_until = time.monotonic() + wait

    def _next_step(self) -> None:
        self._step = _Step(self._step.number + 1)
        self._enter('syncing')
        self._advance()

    def _do_done(self) -> None:
        if self._step.number < int(self._param('max_actions')):
            self._enter('syncing')  # max_actions was raised while idle

def main(args: list[str] | None = None) -> int:
    """Run the explorer until it has done max_actions steps (or Ctrl-C)."""
    return spin_node('maxce_node', MaxceNode, args)
