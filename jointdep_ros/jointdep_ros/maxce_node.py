"""The explorer node: drives the core Explorer's program against the graph, on belief_node's belief.

Every rule of the loop is the core Explorer's (jointdep_core.explorer); this node only carries out
its commands: `Decide` with a Belief rebuilt from belief_node's state (jointdep/belief_state: the
observations and segmentations belief_node holds; this node keeps no belief of its own), `Move` as a
MoveJoints goal (the first only after the server has answered an empty one, which every mover
rejects without moving anything): a rejected goal's reason comes from the server's refusals, an
accepted one's outcome from its GoalStatus and result (jointdep_node.moves; a goal not finished within
`motion_timeout` of ROS time is cancelled: TIMED_OUT; where no result gives the positions it ended at,
the configuration is read again from the joint states, once two in a row agree, before anything is
observed at it), `Learn` by waiting until belief_node holds the
new segmentation of each moved joint (MISSED when cpd_node says, on jointdep/segments/heard, that it has
heard the joint at rest where the motion took it and not counted the motion: its joint states never
reached cpd_node, and the explorer makes it again),
`Query` through the oracle service, `Record` by publishing the
observations and waiting until belief_node's state holds them (republished if belief_node restarted
without them; a reset of the log, seen as a new epoch, ends the wait).

Each chosen action (with the rest of its plan) is latched on jointdep/action, and again with the motion's
outcome when the step is recorded, so a record of the graph holds what the batch runner's step line does.
Its progress (starting, the step chosen last, finished; with a belief revision that holds every
observation recorded) is latched on jointdep/progress, so a monitor sees how far it is at once.
Restarted over an existing log, it continues after the last step of its exploration found there.
However it was started (`jointdep explore`, `jointdep run`, the launch file), it stops with an error
when another graph is on its names (jointdep_ros.crowding), seen for `crowding_wait`.
With `use_sim_time`, motion deadlines follow the simulator's /clock; the state machine itself runs
on a wall-clock timer, so a stopped simulator cannot freeze it.
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Generator
from dataclasses import dataclass
from typing import Any

from rclpy.action import ActionClient
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.task import Future
from rclpy.time import Time
from sensor_msgs.msg import JointState

from jointdep_core.allocator import keep_freed_memory
from jointdep_core.belief import Belief
from jointdep_core.changepoint.learner import default_bin_width
from jointdep_core.changepoint.stream import tracked
from jointdep_core.revisions import Revisions
from jointdep_core.observations import Identity, Observation, format_identity, observation_identity, resume_point
from jointdep_core.explorer import (REPEATS, Chosen, Command, Decide, Explorer, ExplorerSettings, Learn, LearnOutcome,
                                    MotionOutcome, Move, MoveResult, Query, QueryResult, Record)
from jointdep_core.strategies import OBJECTIVES, STRATEGIES
from jointdep_core.world import World, load_world
from jointdep_msgs.action import MoveJoints
from jointdep_msgs.msg import DependencyBelief, ExplorationAction, ExplorationProgress, HeardJoints, LockingObservation
from jointdep_msgs.srv import GetBeliefState, QueryLockingState
from jointdep_node.handshake import Handshake
from jointdep_node.moves import Refusal, Refusals, ended
from jointdep_node.names import (ACTION, BELIEF_LATEST, BELIEF_STATE, HEARD, JOINT_STATES, OBSERVATIONS, ORACLE,
                                 PROGRESS, SEGMENTS, SIM_MOVE)
from jointdep_node.parameters import (Spec, at_least, declare_all, integer_at_least, non_empty, one_of, positive,
                                      topic_name)
from jointdep_node.qos import ACTION_HISTORY, latest_qos, observation_qos, state_qos
from jointdep_node.readiness import Readiness
from jointdep_node.rejections import WARN_PERIOD, Rejections
from jointdep_node.spinning import StopNode, spin_node
from jointdep_ros.conversions import observation_to_msg
from jointdep_ros.crowding import Crowding, any_graph_names, crowded_message
from jointdep_ros.validation import (JointRules, Rejection, RejectionKind, validate_joint_state,
                                     validate_observation, validate_segmentation)

__all__ = ['PARAMETERS', 'MaxceNode', 'main']

STATE_TIMEOUT = 10.0      # [s] a state request unanswered this long is given up (belief_node died) and asked again
REPUBLISH_AFTER = 5.0     # [s] an observation belief_node does not hold after this long is published again
CLOCK_JUMP = 1.0          # [s] ROS time this far behind the time a goal was sent: the simulator restarted
CANCEL_WAIT = 10.0        # [s, wall] a goal cancelled on its timeout this long without a result: its end is unknown
LEARN_NOTICE = 10.0       # [s, wall] borders this late: an error, said again at each doubling of the wait
CROWDING_PERIOD = 1.0     # [s, wall] the graph's names are checked for a second owner this often
PROGRESS_ACK_WAIT = 2.0   # [s] at most this long for the subscribers to acknowledge the last progress before exiting


class _Phase(enum.Enum):
    """Where the node is: waiting for the graph, carrying out the program, or finished."""

    STARTING = 'starting'
    RUNNING = 'running'
    DONE = 'done'


# Every parameter of the node, with its default and check (config/*.yaml and the launch file use these).
PARAMETERS: dict[str, Spec] = {
    'world': Spec('pr2_cabinet', 'built-in world name or world YAML file', non_empty, read_only=True),
    'strategy': Spec('maxce', 'maxce | entropy | random | maxce-plan', one_of(*STRATEGIES), read_only=True),
    'objective': Spec('kl', 'maxce objective: kl (expected KL) | cross_entropy (literal eq. 1)',
                      one_of(*OBJECTIVES), read_only=True),
    'max_actions': Spec(30, 'number of exploration steps', integer_at_least(0), read_only=True),
    'candidates': Spec(4000, 'candidate configurations scored per step', integer_at_least(1), read_only=True),
    'seed': Spec(0, 'seed of the random stream (step k draws from (seed, k))', integer_at_least(0), read_only=True),
    'exploration': Spec('', 'id written into every observation (belief_node may accept only its own)',
                        read_only=True),
    'move_action': Spec(SIM_MOVE, 'MoveJoints action server', topic_name, read_only=True),
    'joint_states_topic': Spec(JOINT_STATES, 'current configuration', topic_name, read_only=True),
    'max_velocity': Spec(0.0, 'speed limit sent with every goal; 0 = the server default', at_least(0.0)),
    'motion_timeout': Spec(60.0, 'seconds of ROS time before a motion goal is cancelled (timed out)', positive),
    'oracle_timeout': Spec(10.0, 'seconds to wait for one oracle answer', positive),
    'oracle_attempts': Spec(3, 'oracle calls per step before the step goes on without an answer',
                            integer_at_least(1)),
    'observers': Spec(1, 'subscribers of jointdep/observations to wait for before the first step (belief_node; '
                      '2 with a monitor such as jointdep explore): observations are volatile, a late one misses them',
                      integer_at_least(0), read_only=True),
    'server_wait': Spec(60.0, 'seconds to wait for the action server, the oracle, belief_node and joint states',
                        positive),
    'learn_timeout': Spec(300.0, 'seconds to wait for the borders of a motion before going on without them (a '
                          'slow cpd_node is waited for: every choice must see the borders of the motions before it)',
                          positive),
    'exit_when_done': Spec(True, 'stop the node after the last step'),
    'initial_sweep': Spec(True, 'before the first action, sweep every joint (upper limit, lower limit, back)',
                          read_only=True),
    'source': Spec('sim', 'source written into the observations (sim, human, ...)', non_empty, read_only=True),
    'tick': Spec(0.01, 'period of the state-machine timer [s, wall]', positive, read_only=True),
    'crowding_wait': Spec(30.0, 'time [s, wall] a second owner of one of the graph\'s names (another graph on them) '
                          'must be seen before the node stops; longer than the DDS lease (Fast DDS: 20 s), for which '
                          'a node that died and was restarted leaves its old endpoints', positive, read_only=True),
    'warn_period': WARN_PERIOD,
}


@dataclass
class _Waiting:
    """The command being carried out and what it waits for."""

    command: Command
    since: float
    future: Future | None = None
    result: Future | None = None
    deadline: Time | None = None
    sent: Time | None = None
    attempts: int = 0
    retry_at: float = 0.0
    published: float = 0.0
    identities: frozenset[Identity] = frozenset()
    epoch: int = -1
    cancelled: float | None = None      # when the goal was cancelled on its timeout [s, monotonic]
    rereading: float | None = None      # since when the configuration is read again from joint states [s, monotonic]
    unknown: str = ''                   # why the motion's end is unknown
    outcome: MotionOutcome = MotionOutcome.TIMED_OUT    # what the motion counts as once the configuration is read
    notice: float = LEARN_NOTICE        # wait [s] after which a late answer of cpd_node is said next
    gone: float | None = None           # when cpd_node was seen to leave the graph during the wait [s, monotonic]


class MaxceNode(Node):
    """Carries out the Explorer's commands with timers and futures; see the module docstring."""

    def __init__(self) -> None:
        super().__init__('maxce_node')
        params = declare_all(self, PARAMETERS)
        self.world: World = load_world(params['world'])
        self.settings = ExplorerSettings(
            strategy=str(params['strategy']), objective=str(params['objective']),
            actions=int(params['max_actions']), candidates=int(params['candidates']), seed=(int(params['seed']),),
            sweep=bool(params['initial_sweep']), source=str(params['source']),
            exploration=str(params['exploration']))
        self.explorer = Explorer(self.world, self.settings)
        self._rules = JointRules.from_world(self.world)
        self.rejections = Rejections.of(self)
        self._config: dict[str, float] = {}
        # two joint states this close in every joint: the furniture stands still (half a belief bin)
        self._still = {joint.name: 0.5 * default_bin_width(joint) for joint in self.world.joints}
        self._previous: dict[str, float] | None = None     # the joint state before the last one taken
        self._standing = False                             # the last two joint states agreed (see _still)
        self._joint_states_topic = str(params['joint_states_topic'])
        self._phase = _Phase.STARTING
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._started = time.monotonic()
        self._program: Generator[Command, object, None] | None = None
        self._waiting: _Waiting | None = None
        self._state: GetBeliefState.Response | None = None
        self._state_future: Future | None = None
        self._state_sent = 0.0       # when the request in flight was sent
        self._revision_seen = -1
        self._before: dict[str, int] = {}        # belief_node's motion counts before the motion in flight
        self._config_before: dict[str, float] = {}   # the configuration before it
        self._heard: HeardJoints | None = None  # cpd_node's latest HeardJoints
        self._cpd_seen = False                  # whether cpd_node's segmentations publisher was ever discovered
        self._bin_width = {joint.name: default_bin_width(joint) for joint in self.world.joints}
        self._move_name = str(params['move_action'])
        self._move = ActionClient(self, MoveJoints, self._move_name)
        self._handshake = Handshake.for_goals(self._move)    # before the first real goal
        self._refusals = Refusals(self, self._move_name)
        self._oracle = self.create_client(QueryLockingState, ORACLE)
        self._belief_state = self.create_client(GetBeliefState, BELIEF_STATE)
        self._action_pub = self.create_publisher(ExplorationAction, ACTION, state_qos(ACTION_HISTORY))
        self._announced: ExplorationAction | None = None     # this step's action until its outcome is published
        self._observation_pub = self.create_publisher(LockingObservation, OBSERVATIONS, observation_qos())
        self._progress_pub = self.create_publisher(ExplorationProgress, PROGRESS, state_qos())
        self._progress = ExplorationProgress(explorer=self.get_fully_qualified_name(),
                                             exploration=self.settings.exploration, steps=self.settings.actions)
        self._progress_revisions = Revisions(None)
        self._observers = int(params['observers'])
        # only until the program starts: from then on the configuration comes from motion results and oracle
        # answers, and 100 Hz of joint states (1 kHz at 10 x real time) would only cost CPU
        self._joint_states: Any = None
        self._listen_to_joint_states()
        self.create_subscription(DependencyBelief, BELIEF_LATEST, self._on_belief, state_qos())
        self.create_subscription(HeardJoints, HEARD, self._on_heard, state_qos())
        self.create_timer(float(params['tick']), self._advance, clock=self._wall)
        self._crowding = Crowding(self, any_graph_names(self._move_name), settle=float(params['crowding_wait']))
        self.create_timer(CROWDING_PERIOD, self._check_alone, clock=self._wall)
        self.get_logger().info(f'exploring {self.world.name} with {self.settings.strategy} for '
                               f'{self.settings.actions} actions (seed {list(self.settings.seed)})')
        self._publish_progress(ExplorationProgress.STARTING)
        self._readiness = Readiness(self, graph='a first check of the graph')

    # --- inputs --------------------------------------------------------------------------------
    def _param(self, name: str) -> Any:
        return self.get_parameter(name).value

    def _listen_to_joint_states(self) -> None:
        """Take the configuration from joint states: at the start, and after a motion whose end is unknown."""
        self._previous, self._standing = None, False
        self._joint_states = self.create_subscription(JointState, self._joint_states_topic,
                                                      self._on_joint_state, latest_qos())

    def _stop_listening(self) -> None:
        """From here on the configuration comes from motion results and oracle answers."""
        if self._joint_states is not None:
            self.destroy_subscription(self._joint_states)
            self._joint_states = None

    def _on_joint_state(self, msg: JointState) -> None:
        sample = validate_joint_state(msg, self._rules)
        if isinstance(sample, Rejection):
            self.rejections.reject(self._joint_states.topic_name, sample)
            return
        positions = sample.as_dict()
        previous = self._previous
        self._standing = previous is not None and all(
            name in previous and abs(position - previous[name]) <= self._still[name]
            for name, position in positions.items())
        self._previous = positions
        self._config.update(positions)

    def _on_belief(self, msg: DependencyBelief) -> None:
        exploration = str(msg.exploration)
        if self.settings.exploration and exploration and exploration != self.settings.exploration:
            self.rejections.reject(BELIEF_LATEST, Rejection(
                RejectionKind.OTHER_EXPLORATION, f'exploration is {exploration!r}, not {self.settings.exploration!r}'))
            return
        names = [joint.joint for joint in msg.joints]
        if len(names) > len(self.world.names) or any(name not in self.world.names for name in names):
            self.rejections.reject(BELIEF_LATEST, Rejection(
                RejectionKind.UNKNOWN_NAME, f'joints names {len(names)} joints, not those of {self.world.name}'))
            return
        self._revision_seen = int(msg.revision)

    def _on_heard(self, msg: HeardJoints) -> None:
        if not len(msg.names) == len(msg.positions) == len(msg.motions):
            self.rejections.reject(HEARD, Rejection(RejectionKind.LENGTH_MISMATCH, f'{len(msg.names)} names, '
                                                    f'{len(msg.positions)} positions, {len(msg.motions)} motions'))
            return
        self._heard = msg

    def _check_alone(self) -> None:
        """Stop (StopNode) when another graph is on this one's names (see jointdep_ros.crowding)."""
        problems = self._crowding.problems()
        if problems:
            raise StopNode(1, crowded_message(problems, domain=self.context.get_domain_id(),
                                              namespace=self.get_namespace()))

    # --- belief_node's state ---------------------------------------------------------------------
    def _refresh_state(self) -> GetBeliefState.Response | None:
        """The latest state; asks again when belief_node published another revision (no poll: they never repeat)."""
        future = self._state_future
        now = time.monotonic()
        if future is not None and future.done():
            self._state_future = None
            if future.result() is not None:
                self._state = future.result()
        elif future is not None and now - self._state_sent > STATE_TIMEOUT:
            # a request to a belief_node that died is never answered: forget it, or nothing is asked again
            self._belief_state.remove_pending_request(future)
            self._state_future = None
            self.get_logger().warning(f'{self._belief_state.srv_name}: no answer within {STATE_TIMEOUT:g} s '
                                      '(belief_node restarted?): asking again')
        if self._state_future is None:
            stale = self._state is None or self._revision_seen != self._state.revision
            if stale and self._belief_state.service_is_ready():
                self._state_sent = now
                self._state_future = self._belief_state.call_async(GetBeliefState.Request())
        return self._state

    def _belief(self, state: GetBeliefState.Response) -> Belief:
        """The belief of belief_node's state, rebuilt (not kept: belief_node is its one owner)."""
        segmentations = {}
        for msg in state.segmentations:
            segmentation = validate_segmentation(msg)
            if isinstance(segmentation, Rejection):
                self.rejections.reject(BELIEF_STATE, segmentation)
                continue
            segmentations[segmentation.joint] = segmentation
        belief = Belief(self.world, segmentations=segmentations, use_changepoints=state.use_changepoints,
                        alpha=(state.alpha_unlocked, state.alpha_locked), max_masters=max(1, int(state.max_masters)))
        belief.extend(self._held_observations(state))
        return belief

    def _held_observations(self, state: GetBeliefState.Response) -> list[Observation]:
        """The observations of belief_node's state that pass the checks (others are warned about, left out)."""
        held = []
        for msg in state.observations:
            observation = validate_observation(msg, self._rules)
            if isinstance(observation, Rejection):
                self.rejections.reject(BELIEF_STATE, observation)
                continue
            held.append(observation)
        return held

    # --- the program -----------------------------------------------------------------------------
    def _advance(self) -> None:
        if self._phase is _Phase.STARTING:
            self._start()
            return
        if self._phase is _Phase.RUNNING and self._waiting is not None:
            answer = self._work(self._waiting)
            if answer is not _PENDING:
                self._waiting = None
                self._next(answer)

    def _start(self) -> None:
        unheard = [n for n in self.world.names if n not in self._config]
        clock_ready = self.get_clock().now().nanoseconds > 0
        missing = {key: what for key, what, ready in (
            ('move', f'action server {self._move_name} to answer a goal', self._handshake.answered()),
            ('oracle', f'service {self._oracle.srv_name}', self._oracle.service_is_ready()),
            ('belief_service', f'service {self._belief_state.srv_name}', self._belief_state.service_is_ready()),
            ('states', f'joint states of {", ".join(unheard)} ({self._discovered(self._joint_states_topic)})'
             if unheard else '', not unheard),
            ('clock', '' if clock_ready else f'the clock (use_sim_time; {self._discovered("/clock")})', clock_ready),
            ('observers', f'{self._observers} subscribers of {self._observation_pub.topic_name} (has '
             f'{self._observation_pub.get_subscription_count()})',
             self._observation_pub.get_subscription_count() >= self._observers),
        ) if not ready}
        state = self._refresh_state() if not missing else None
        if state is not None and state.use_changepoints and self.settings.learn_borders:
            # cpd_node publishes its segmentations once it hears joint states: until then it would miss motions
            deaf = sorted(set(self.world.names) - {m.joint for m in state.segmentations})
            if deaf:
                missing['cpd'] = 'cpd_node to hear the joint states of ' + ', '.join(deaf)
        if state is None and not missing:
            missing['belief_state'] = f'the state of belief_node ({self._belief_state.srv_name})'
        self._readiness.waiting_for(missing)
        if not missing and state is not None:
            observations = self._held_observations(state)
            first = resume_point(observations, self.settings.exploration)
            if first is not None:
                self.get_logger().info(f'belief_node holds {len(observations)} observations: continuing at step '
                                       f'{first}')
            elif state.next_step:          # a reset cleared this exploration's steps: their identities are taken
                first = int(state.next_step)
                self.get_logger().info(f'the observation log was reset (epoch {state.epoch}): continuing at step '
                                       f'{first}')
            self._program = self.explorer.program(self._configuration(), first_step=first)
            self._stop_listening()
            self._phase = _Phase.RUNNING
            self._next(None)
            return
        waited = time.monotonic() - self._started
        if waited > float(self._param('server_wait')):
            raise StopNode(1, f'gave up after {waited:.0f} s waiting for {"; ".join(missing.values())}')

    def _discovered(self, topic: str) -> str:
        """The publishers of `topic` (remapped) that are discovered: a node deaf to one is told from one missing.
        Asked only while the input is missing (the start runs every tick)."""
        name = self.resolve_topic_name(topic)
        count = self.count_publishers(name)
        if not count:
            return f'no publisher of {name}'
        return f'{count} publisher{"s" * (count != 1)} of {name}, nothing heard yet'

    def _configuration(self) -> dict[str, float]:
        return {name: self._config[name] for name in self.world.names}

    def _next(self, answer: object) -> None:
        """Send `answer` to the program and start its next command (answered at once where possible)."""
        assert self._program is not None
        while True:
            try:
                command = self._program.send(answer)
            except StopIteration:
                self._finish()
                return
            self._waiting = _Waiting(command, time.monotonic())
            answer = self._begin(self._waiting)
            if answer is _PENDING:
                return
            self._waiting = None

    def _publish_progress(self, phase: int, step: int | None = None) -> None:
        """A new revision of the progress; its belief revision is that of the state the last wait saw."""
        progress = self._progress
        progress.revision = self._progress_revisions.next()
        progress.header.stamp = self.get_clock().now().to_msg()
        progress.phase = phase
        progress.step = progress.step if step is None else step
        progress.belief_revision = self._state.revision if self._state is not None else 0
        self._progress_pub.publish(progress)

    def _finish(self) -> None:
        self._phase = _Phase.DONE
        self._publish_progress(ExplorationProgress.FINISHED)
        self.get_logger().info(f'exploration finished after {self.settings.actions} steps')
        if bool(self._param('exit_when_done')):
            # a monitor must see FINISHED: a message not acknowledged when the node ends is lost with it
            self._progress_pub.wait_for_all_acked(Duration(seconds=PROGRESS_ACK_WAIT))
            raise StopNode(0, 'exploration finished')

    # --- commands ----------------------------------------------------------------------------------
    def _begin(self, waiting: _Waiting) -> object:
        """Start carrying out a command; its answer, or _PENDING."""
        command = waiting.command
        if isinstance(command, Chosen):
            self._announce(command)
            return None
        if isinstance(command, Move):
            state = self._state
            self._before = {m.joint: int(m.motions) for m in state.segmentations} if state is not None else {}
            self._config_before = dict(self._config)
            goal = MoveJoints.Goal(names=list(command.targets), positions=list(command.targets.values()),
                                   max_velocity=float(self._param('max_velocity')))
            waiting.future = self._move.send_goal_async(goal)
            waiting.sent = self.get_clock().now()
            waiting.deadline = waiting.sent + Duration(seconds=float(self._param('motion_timeout')))
            return _PENDING
        if isinstance(command, Record):
            for observation in command.observations:
                self._observation_pub.publish(observation_to_msg(observation, self.get_clock().now().to_msg()))
            waiting.published = time.monotonic()
            waiting.identities = frozenset(observation_identity(o) for o in command.observations)
            waiting.epoch = self._state.epoch if self._state is not None else -1
            self._report(command)
        return self._work(waiting)

    def _work(self, waiting: _Waiting) -> object:
        """Progress of the command in flight: its answer, or _PENDING."""
        command = waiting.command
        if isinstance(command, Move):
            return self._moving(waiting, command)
        if isinstance(command, Query):
            return self._querying(waiting, command)
        state = self._refresh_state()
        if state is None:
            return _PENDING
        if isinstance(command, Decide):
            return self._belief(state)
        if isinstance(command, Learn):
            return self._learned(waiting, command, state)
        if isinstance(command, Record):
            return self._recorded(waiting, command, state)
        raise StopNode(1, f'the explorer sent an unknown command {command!r}')

    def _announce(self, command: Chosen) -> None:
        action = command.action
        msg = ExplorationAction(step=command.step, strategy=self.settings.strategy, names=list(action.target),
                                target=[float(t) for t in action.target.values()], moved=list(action.moved),
                                query_joint=action.query_joint, score=float(action.score),
                                plan_names=[joint for joint, _ in action.plan],
                                plan_targets=[float(target) for _, target in action.plan],
                                outcome=ExplorationAction.OUTCOME_PENDING)
        msg.header.stamp = self.get_clock().now().to_msg()
        self._action_pub.publish(msg)
        self._announced = msg
        self._publish_progress(ExplorationProgress.RUNNING, command.step)
        moves = ', '.join(f'{n} to {action.target[n]:.4f}' for n in action.moved) or 'nothing'
        self.get_logger().info(f'step {command.step}: move {moves}, query {action.query_joint} '
                               f'(score {action.score:.4f})')

    def _moving(self, waiting: _Waiting, command: Move) -> object:
        what = f'step {command.step}' if not command.sweep else f'sweep of {", ".join(command.targets)}'
        if waiting.rereading is not None:
            return self._reread(waiting, command, what)
        now = self.get_clock().now()
        if waiting.sent is not None and now < waiting.sent - Duration(seconds=CLOCK_JUMP):
            self.get_logger().warning(f'{what}: the clock jumped back from {waiting.sent.nanoseconds * 1e-9:.3f} s to '
                                      f'{now.nanoseconds * 1e-9:.3f} s: the simulator restarted and the motion goal '
                                      'is lost (timed out: no evidence)')
            return self._unknown_end(waiting, what, 'the simulator restarted')
        if waiting.result is None:
            if waiting.future is None or not waiting.future.done():
                if waiting.deadline is not None and now > waiting.deadline:
                    self.get_logger().warning(f'{what}: the goal was not even accepted within '
                                              f'{float(self._param("motion_timeout")):g} s (timed out: no evidence)')
                    return self._unknown_end(waiting, what, 'not accepted')
                return _PENDING
            handle = waiting.future.result()
            if handle is None or not handle.accepted:
                refused = (self._refusals.of(handle) if handle is not None
                           else Refusal(MotionOutcome.REJECTED_INVALID, 'no goal response'))
                return _PENDING if refused is None else self._moved(command, refused.outcome, refused.message)
            waiting.result = handle.get_result_async()
        if not waiting.result.done():
            if waiting.cancelled is None and waiting.deadline is not None and now > waiting.deadline:
                self.get_logger().warning(f'{what}: not finished after {float(self._param("motion_timeout")):g} s; '
                                          'cancelling it (timed out: no evidence)')
                handle = waiting.future.result() if waiting.future is not None else None
                if handle is not None:
                    handle.cancel_goal_async()
                waiting.cancelled = time.monotonic()
            if waiting.cancelled is not None and time.monotonic() - waiting.cancelled > CANCEL_WAIT:
                return self._unknown_end(waiting, what, f'timed out; no result {CANCEL_WAIT:g} s after the cancel')
            return _PENDING
        wrapped = waiting.result.result()
        if wrapped is None:
            return self._unknown_end(waiting, what, 'no result')
        result = wrapped.result
        outcome = ended(wrapped.status, result)
        if waiting.cancelled is not None:
            outcome = MotionOutcome.TIMED_OUT      # cancelled by this node on its timeout
        achieved = len(result.achieved) == len(command.targets) and all(math.isfinite(p) for p in result.achieved)
        if outcome.moved and not achieved:
            return self._unknown_end(waiting, what, f'{outcome.name.lower()}, and the result has no position of '
                                                    + ', '.join(command.targets), outcome)
        if achieved:
            self._config.update(zip(command.targets, (float(p) for p in result.achieved)))
        if outcome is not MotionOutcome.REACHED:
            self.get_logger().info(f'{what}: {outcome.name.lower()}' + (f' ({result.message})' if result.message
                                                                      else ''))
        return self._moved(command, outcome, result.message)

    def _unknown_end(self, waiting: _Waiting, what: str, reason: str,
                     outcome: MotionOutcome = MotionOutcome.TIMED_OUT) -> object:
        """A motion ended where no result says: read the configuration again before anything is observed at it."""
        self.get_logger().warning(f'{what}: {reason}; the furniture may have moved: reading the configuration '
                                  f'again from {self._joint_states_topic}')
        waiting.rereading, waiting.unknown, waiting.outcome = time.monotonic(), reason, outcome
        self._listen_to_joint_states()
        return _PENDING

    def _reread(self, waiting: _Waiting, command: Move, what: str) -> object:
        """The motion's outcome once two joint states in a row agree (the furniture stands); StopNode if none come."""
        assert waiting.rereading is not None
        if self._standing:
            self._stop_listening()
            self.get_logger().info(f'{what}: the configuration is now ' + ', '.join(
                f'{name} {self._config[name]:.4f}' for name in self.world.names))
            return self._moved(command, waiting.outcome, waiting.unknown)
        limit = float(self._param('server_wait'))
        if time.monotonic() - waiting.rereading > limit:
            raise StopNode(1, f'{what}: {waiting.unknown}, and no two agreeing joint states on '
                              f'{self._joint_states_topic} within {limit:g} s: the configuration is unknown, '
                              'nothing more can be observed')
        return _PENDING

    def _moved(self, command: Move, outcome: MotionOutcome, message: str) -> MoveResult:
        if not outcome.is_evidence:
            self.get_logger().warning(f'motion of {", ".join(command.targets)}: {outcome.name.lower()} '
                                      f'({message}); no observation is made of it')
        return MoveResult(outcome, self._configuration(), message)

    def _learned(self, waiting: _Waiting, command: Learn, state: GetBeliefState.Response) -> object:
        """LEARNED once belief_node holds a new motion count of every joint of `command`; MISSED once cpd_node has
        heard one of them where the motion took it without counting the motion (`_unheard`); TIMED_OUT after
        learn_timeout.

        A cpd_node that is slow or stopped for a while gets the joint states it missed from the publisher's
        history (JOINT_STATE_DEPTH) and counts the motion late, so it is waited for. Joint states lost to it (it
        was dropped from the graph past its DDS lease, or a queue overflowed) leave it hearing the joint at rest
        elsewhere with the count unchanged: nothing more will come of that motion.
        """
        if not state.use_changepoints:
            return LearnOutcome.LEARNED
        motions = {m.joint: int(m.motions) for m in state.segmentations}
        missing = [j for j in command.joints if motions.get(j, 0) <= self._before.get(j, 0)]
        now = time.monotonic()
        waited = now - waiting.since
        if not missing:
            if waiting.notice > LEARN_NOTICE:        # the wait was said to be late
                self.get_logger().info(f'cpd_node answered after {waited:.0f} s: borders of '
                                       f'{", ".join(command.joints)} learned')
            return LearnOutcome.LEARNED
        self._watch_cpd_node(waiting, now)
        unheard = self._unheard(missing)
        if unheard:
            then = ('the motion is made again' if command.repeat < REPEATS
                    else f'going on without its borders (made again {REPEATS} times)')
            self.get_logger().error(f'cpd_node missed the motion of {", ".join(unheard)}: it hears '
                                    + ', '.join(f'{j} at {self._heard_at(j):.4g}, not at {self._config_before[j]:.4g}'
                                                for j in unheard)
                                    + f' any more, and has not counted a motion (its joint states were lost to it); '
                                    f'{then}')
            return LearnOutcome.MISSED
        if waited > waiting.notice:
            waiting.notice *= 2.0
            self.get_logger().error(f'cpd_node has not answered for {waited:.0f} s: no new borders of '
                                    f'{", ".join(missing)} after the last motion (stopped, hung or overloaded?); '
                                    f'waiting at most {float(self._param("learn_timeout")):g} s (learn_timeout)')
        if waited > float(self._param('learn_timeout')):
            self.get_logger().warning(f'no new borders of {", ".join(missing)} from cpd_node within '
                                      f'{float(self._param("learn_timeout")):g} s; going on without them')
            return LearnOutcome.TIMED_OUT
        return _PENDING

    def _unheard(self, missing: list[str]) -> list[str]:
        """Of `missing`, the joints cpd_node has heard at rest nearer the motion's end than its start (and further
        than a counted motion from the start), with a motion count not above the one before the motion."""
        heard = self._heard
        if heard is None or not heard.idle:
            return []
        counts = dict(zip(heard.names, heard.motions))
        unheard = []
        for joint in missing:
            start, end, at = self._config_before.get(joint), self._config.get(joint), self._heard_at(joint)
            if start is None or end is None or counts.get(joint, 0) > self._before.get(joint, 0):
                continue
            if tracked(self._bin_width[joint], start, at) and abs(at - end) < abs(at - start):     # False for NaN
                unheard.append(joint)
        return unheard

    def _heard_at(self, joint: str) -> float:
        """Where cpd_node last heard `joint` (NaN if it has not said)."""
        heard = self._heard
        if heard is None or joint not in heard.names:
            return math.nan
        return float(heard.positions[list(heard.names).index(joint)])

    def _watch_cpd_node(self, waiting: _Waiting, now: float) -> None:
        """Say when cpd_node leaves the graph (no publisher of its segmentations any more: its DDS lease ran out, or
        it died) and when it is back; a publisher not discovered yet is no departure."""
        present = self.count_publishers(SEGMENTS) > 0
        self._cpd_seen = self._cpd_seen or present
        if not present and self._cpd_seen and waiting.gone is None:
            waiting.gone = now
            self.get_logger().error(f'cpd_node has left the graph ({self.resolve_topic_name(SEGMENTS)} has no '
                                    f'publisher): stopped, or its host hung, for longer than its DDS lease; the '
                                    'motions made meanwhile go unheard')
        elif present and waiting.gone is not None:
            self.get_logger().info(f'cpd_node is back in the graph after {now - waiting.gone:.0f} s')
            waiting.gone = None

    def _querying(self, waiting: _Waiting, command: Query) -> object:
        now = time.monotonic()
        if waiting.future is None:
            if now < waiting.retry_at:
                return _PENDING
            waiting.attempts += 1
            waiting.future = self._oracle.call_async(QueryLockingState.Request(joint=command.joint))
            waiting.retry_at = now + float(self._param('oracle_timeout'))
            return _PENDING
        if not waiting.future.done():
            if now <= waiting.retry_at:
                return _PENDING
            self._oracle.remove_pending_request(waiting.future)
            return self._oracle_failed(waiting, command, f'no answer within {float(self._param("oracle_timeout")):g} s')
        answer = waiting.future.result()
        if answer is None or not answer.success:
            return self._oracle_failed(waiting, command, answer.message if answer is not None else 'the call failed')
        positions = self._configuration()
        if len(answer.names) == len(answer.positions):
            positions.update({n: float(p) for n, p in zip(answer.names, answer.positions)
                              if n in self.world.names and math.isfinite(p)})
        p_wrong = float(answer.p_wrong)
        if not 0.0 <= p_wrong < 0.5:      # also NaN
            return self._oracle_failed(waiting, command, f'the answer says p_wrong {p_wrong}, outside [0, 0.5)')
        return QueryResult(bool(answer.locked), positions, p_wrong)

    def _oracle_failed(self, waiting: _Waiting, command: Query, reason: str) -> object:
        attempts = int(self._param('oracle_attempts'))
        waiting.future = None
        if waiting.attempts < attempts:
            self.get_logger().warning(f'step {command.step}: oracle attempt {waiting.attempts} of {attempts} '
                                      f'failed: {reason}; asking again')
            waiting.retry_at = time.monotonic() + 1.0
            return _PENDING
        self.get_logger().error(f'step {command.step}: the oracle did not answer after {attempts} attempts '
                                f'({reason}); no observation of {command.joint}')
        return None

    def _recorded(self, waiting: _Waiting, command: Record, state: GetBeliefState.Response) -> object:
        if waiting.epoch >= 0 and state.epoch != waiting.epoch:
            self.get_logger().warning('the observation log was reset: going on from the new log')
            return None
        missing = waiting.identities - {observation_identity(m) for m in state.observations}
        if not missing:
            return None
        if time.monotonic() - waiting.published > REPUBLISH_AFTER:
            self.get_logger().warning(f'belief_node does not hold {len(missing)} observations of step '
                                      f'{_step(command)} yet: publishing them again')
            for observation in command.observations:
                if observation_identity(observation) in missing:
                    self._observation_pub.publish(observation_to_msg(observation, self.get_clock().now().to_msg()))
            waiting.published = time.monotonic()
        return _PENDING

    def _report(self, command: Record) -> None:
        """Log the step's observations; publish its action again with the motion's outcome (same header)."""
        report = command.report
        if report is not None and self._announced is not None and self._announced.step == report.step:
            self._announced.outcome = (ExplorationAction.OUTCOME_NONE if report.outcome is None
                                       else int(report.outcome))
            self._action_pub.publish(self._announced)
            self._announced = None
        for observation in command.observations:
            self.get_logger().info(f'observation {format_identity(observation)}: {observation.joint} is '
                                   f'{"locked" if observation.locked else "unlocked"} ({observation.source})')


def _step(command: Record) -> int:
    return command.report.step if command.report is not None else 0


class _Pending:
    """The answer of a command still in flight."""


_PENDING = _Pending()


def main(args: list[str] | None = None) -> int:
    """Run the explorer until it has done max_actions steps (or Ctrl-C)."""
    keep_freed_memory()
    return spin_node('maxce_node', MaxceNode, args)

