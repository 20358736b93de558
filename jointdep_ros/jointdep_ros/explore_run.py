"""One exploration run: the node graph as processes, a monitor node on the topics, the run record."""

from __future__ import annotations

import errno
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from rcl_interfaces.msg import Log
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from jointdep_core.explorer import MotionOutcome
from jointdep_core.observation_log import read_observation_log
from jointdep_core.observations import FAILED_MOTION, MOTION_SOURCES, SWEEP, Identity, Observation, observation_identity
from jointdep_core.world import World, world_to_yaml
from jointdep_msgs.msg import DependencyBelief, ExplorationAction, JointSegmentation, LockingObservation
from jointdep_node.context import PrivateNode
from jointdep_node.interrupts import held
from jointdep_node.names import ACTION, BELIEF, CLOCK, OBSERVATIONS, SEGMENTS
from jointdep_node.processes import Child, ProcessGroup, restartable
from jointdep_node.qos import ACTION_HISTORY, BELIEF_HISTORY, observation_qos, state_qos
from jointdep_node.readiness import ReadinessWatch
from jointdep_node.rejections import read_exit_line
from jointdep_ros.conversions import belief_from_msg, observation_to_msg
from jointdep_ros.crowding import Crowding, crowded_message, owned_names
from jointdep_ros.errors import ExploreError
from jointdep_ros.robots import Robot, robot_nodes, wiring
from jointdep_sim.ticks import QUIET_IDLE_RATE

__all__ = ['Exploration', 'ExploreSettings', 'count_correct', 'graph_remaps', 'rejections_at_exit',
           'robot_side_parameters']

SIM_PACKAGE = 'jointdep_sim'
ROS_PACKAGE = 'jointdep_ros'
HUMAN_ORACLE_TIMEOUT = 3600.0  # a person may take a while; maxce_node waits this long per answer
RESPAWN_ORACLE_ATTEMPTS = 6     # with --respawn, oracle calls per step: a restarting fake_pr2 is waited for
MONITORED_OBSERVERS = 2         # maxce_node waits for belief_node and this command's monitor before its first step
FINAL_WAIT = 30.0               # [s] at most this long for the belief of the last logged observations
ROSOUT_DEPTH = 100              # log lines of the graph's nodes the monitor queues between two spins


@dataclass(frozen=True)
class ExploreSettings:
    """What `jointdep explore` was asked for."""

    strategy: str
    objective: str
    use_changepoints: bool
    actions: int
    seed: int
    candidates: int
    oracle: str
    log: Path
    run_dir: Path
    timeout: float
    rate: float = 1.0
    sim_seed: int = 0
    namespace: str = ''
    exploration: str = ''
    respawn: int = 0
    resume: bool = False
    max_masters: int = 2
    robot: Robot = Robot.GRIPPER
    attach: bool = False      # the robot side (fake_pr2 or a robot's drivers) runs already: not started here


def motion_journal(log: Path) -> Path:
    """cpd_node's motion journal next to the observation log (`obs.jsonl` -> `obs.motions.jsonl`)."""
    return log.with_name(log.stem + '.motions.jsonl')


def remove_stale_journal(log: Path) -> None:
    """Remove the motion journal next to `log` if the log holds no observations: it is the border profile of an
    exploration whose log is gone, not this one's. ExploreError, naming the file and the cause, if it cannot be."""
    journal = motion_journal(log)
    if not journal.exists() or (log.exists() and log.stat().st_size > 0):
        return
    try:
        journal.unlink()
    except OSError as exc:
        cause = errno.errorcode.get(exc.errno or 0, 'OSError')
        raise ExploreError(f'{journal}: cannot remove the motion journal of an earlier exploration ({cause}: '
                           f'{exc.strerror or exc}), which the log beside it no longer holds: cpd_node would start '
                           'from its border profiles. Remove it, or give a --log in a folder that can be '
                           'written') from exc


def graph_remaps(namespace: str) -> dict[str, str]:
    """Remaps that move a whole graph into `namespace`, its simulated /clock included."""
    if not namespace:
        return {}
    ns = '/' + namespace.strip('/')
    return {'__ns': ns, CLOCK: ns + CLOCK}


def robot_side_parameters(world: str, rate: float, run_dir: Path, robot: Robot = Robot.GRIPPER,
                          seed: int = 0) -> dict[str, Any]:
    """The parameters of the fake_pr2 an exploration runs on `world` (a world file or name) at `rate`: the one
    `jointdep explore` starts, or one started on the robot's host before `jointdep explore --attach`."""
    return ({'world': world, 'rate': rate, 'seed': seed, 'idle_state_rate': QUIET_IDLE_RATE,
             'state_file': str(run_dir / 'fake_pr2_state.json')} | wiring(robot, 'fake_pr2'))


def count_correct(belief: Mapping[str, Mapping[str, float]], truth: Mapping[str, str]) -> int:
    """Joints whose true master set (or independence), as a candidate name, has probability >= 0.5 (Sec. IV-C)."""
    return sum(belief[joint].get(label, 0.0) >= 0.5 for joint, label in truth.items())


def _seconds(stamp: Any) -> float:
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def rejections_at_exit(children: Sequence[Child]) -> dict[str, dict[str, int]]:
    """node -> kind -> inputs refused, summed over the logs of `children` (every run of a respawned node)."""
    found: dict[str, dict[str, int]] = {}
    for child in children:
        for line in child.output().splitlines():
            read = read_exit_line(line)
            if read is not None:
                counts = found.setdefault(child.name, {})
                for kind, count in read.items():
                    counts[kind] = counts.get(kind, 0) + count
    return found


def _outcome(action: ExplorationAction | None) -> str | None:
    """The step's motion outcome as episode lines write it ("reached", ...; "pending": its end was not heard);
    None: nothing moved."""
    if action is None or action.outcome == ExplorationAction.OUTCOME_NONE:
        return None
    return 'pending' if action.outcome == ExplorationAction.OUTCOME_PENDING else MotionOutcome(action.outcome).label


def _top(belief: dict[str, float]) -> tuple[str, float]:
    return max(belief.items(), key=lambda item: item[1])


class ExploreMonitor(PrivateNode):
    """A node in this process that records actions, observations and beliefs (all latched or deep).

    With an `exploration` id it keeps only that exploration's observations and beliefs, as belief_node
    does, and counts the others in `foreign`, per topic in `foreign_topics` (another graph on the same topics).
    """

    def __init__(self, namespace: str, exploration: str = '', *, base: int | None = None) -> None:
        super().__init__('jointdep_explore_monitor', namespace=namespace)
        self.exploration = exploration
        self._base = base          # observations belief_node holds before this run's first, None: not known yet
        self.foreign = 0
        self.foreign_topics: dict[str, int] = {}
        self.actions: dict[int, ExplorationAction] = {}
        self.observations: list[LockingObservation] = []
        self.beliefs: dict[int, DependencyBelief] = {}
        self.latest: DependencyBelief | None = None
        self.first_epoch: int | None = None
        self.reset_seen = False
        self.node.create_subscription(ExplorationAction, ACTION,
                                      lambda m: self.actions.__setitem__(m.step, m), state_qos(ACTION_HISTORY))
        self.node.create_subscription(LockingObservation, OBSERVATIONS, self._on_observation,
                                      observation_qos())
        self.node.create_subscription(DependencyBelief, BELIEF,
                                      self._on_belief, state_qos(BELIEF_HISTORY))
        self.node.create_subscription(JointSegmentation, SEGMENTS,
                                      lambda m: self.segments.__setitem__(m.joint, m), state_qos(64))
        self.segments: dict[str, JointSegmentation] = {}
        self._identities: set[Identity] = set()
        self.arrivals: list[float | None] = []     # monotonic arrival of each observation; None: taken from the log
        # loggers of nodes in this namespace are `<ns with dots>.<node>`
        self._logger_prefix = ''.join(part + '.' for part in namespace.strip('/').split('/') if part)
        self.node_errors: list[str] = []            # `node: message` of every ERROR the graph's nodes logged
        # transient local, as rcl's /rosout publishers: a line logged before discovery matched them is not lost
        self.node.create_subscription(Log, '/rosout', self._on_log,
                                      QoSProfile(depth=ROSOUT_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                                                 durability=DurabilityPolicy.TRANSIENT_LOCAL))

    @property
    def base(self) -> int:
        """Observations belief_node held before this run's first one: 0 for a new log, else (a resumed log) the
        fewest any belief held."""
        if self._base is not None:
            return self._base
        return min(self.beliefs) if self.beliefs else 0

    def count_after(self, index: int) -> int:
        """The observation count of the belief that holds this run's observations up to `index` (0-based)."""
        return self.base + index + 1

    def after(self, index: int) -> DependencyBelief | None:
        """The first belief that holds this run's observations up to `index` (0-based) included: the one after
        exactly that many, or the first later one when a belief_node died before this monitor heard the ones
        in between (they will never come: its restart publishes only from the count it reloads)."""
        wanted = self.count_after(index)
        if wanted in self.beliefs:
            return self.beliefs[wanted]
        later = [count for count in self.beliefs if count > wanted]
        return self.beliefs[min(later)] if later else None

    def _on_belief(self, msg: DependencyBelief) -> None:
        """Keep the first belief after each observation count (the one the next step saw) and the latest."""
        if self._foreign(msg.exploration, BELIEF):
            return
        if self.first_epoch is None:
            self.first_epoch = msg.epoch
        self.latest = msg
        if msg.epoch != self.first_epoch:      # after a reset, counts start over: only the latest belief is meaningful
            self.reset_seen = True
            return
        self.beliefs.setdefault(msg.observations, msg)

    def _on_observation(self, msg: LockingObservation) -> None:
        """Keep each observation once (maxce_node publishes again what belief_node did not take)."""
        if self._foreign(msg.exploration, OBSERVATIONS):
            return
        identity = observation_identity(msg)
        if identity not in self._identities:
            self._identities.add(identity)
            self.observations.append(msg)
            self.arrivals.append(time.monotonic())

    def _on_log(self, msg: Log) -> None:
        """Keep the errors of this namespace's nodes: a node that cannot go on, or a journal that switched off."""
        node = msg.name[len(self._logger_prefix):]
        if (msg.level >= Log.ERROR and msg.name.startswith(self._logger_prefix) and node and '.' not in node
                and node != self.node.get_name()):
            self.node_errors.append(f'{node}: {msg.msg}')

    def _foreign(self, exploration: str, topic: str) -> bool:
        """True (and counted, per `topic`) for a message of another exploration than the monitored one."""
        if self.exploration and exploration != self.exploration:
            self.foreign += 1
            self.foreign_topics[topic] = self.foreign_topics.get(topic, 0) + 1
            return True
        return False

    def complete_from(self, logged: Sequence[Observation]) -> list[Observation]:
        """Make this run's observations belief_node's, in its log's order; return those taken from the log.

        A publisher that dies (a killed maxce_node) may have delivered its last observation to belief_node but
        not to this reader, and the restarted one does not publish again what belief_node holds.
        """
        received = {observation_identity(m): (m, t) for m, t in zip(self.observations, self.arrivals)}
        run = logged[self.base:]
        taken = [o for o in run if observation_identity(o) not in received]
        if taken:
            pairs = [received.get(observation_identity(o), (observation_to_msg(o), None)) for o in run]
            self.observations = [m for m, _ in pairs]
            self.arrivals = [t for _, t in pairs]
            self._identities = {observation_identity(o) for o in run}
        return taken


class Exploration:
    """Starts the graph, prints progress per step, returns the record; `stop` always cleans up."""

    def __init__(self, world: World, settings: ExploreSettings, *, out: TextIO) -> None:
        self.world = world
        self.settings = settings
        self.out = out
        self.truth = world.truth_labels()
        self.graph = ProcessGroup(settings.run_dir, restartable(os.environ) if settings.respawn else None)
        self._monitor: ExploreMonitor | None = None
        self._crowding: Crowding | None = None
        self._readiness: ReadinessWatch | None = None
        self._readiness_shown: dict[str, tuple[bool, tuple[str, ...]]] = {}
        self._printed = 0
        self._lost_shown = False       # the warning that beliefs of a dead belief_node were never heard, once
        self._errors_printed = 0
        self.restarts: list[dict[str, Any]] = []
        self._ended: list[Child] = []       # runs of respawned nodes: their logs hold their rejection counts
        self._started = time.monotonic()

    # --- running -------------------------------------------------------------------------------
    def _start_graph(self) -> Child:
        s = self.settings
        world_file = s.run_dir / 'world.yaml'
        world_file.write_text(world_to_yaml(self.world), encoding='utf-8')
        world = str(world_file)
        remaps = graph_remaps(s.namespace)
        sim_time = {'use_sim_time': True}
        try:
            if not s.attach:
                robot_side = robot_side_parameters(world, s.rate, s.run_dir, s.robot, s.sim_seed)
                self.graph.start_node(SIM_PACKAGE, 'fake_pr2', robot_side, remaps=remaps)
            for node in robot_nodes(s.robot):      # pr2: proprioception_node, arm_mover (robot stamps, wall timers)
                self.graph.start_node(ROS_PACKAGE, node, {'world': world}, remaps=remaps)
            if s.use_changepoints:
                self.graph.start_node(ROS_PACKAGE, 'cpd_node', {'world': world, 'journal': str(motion_journal(s.log))}
                                      | wiring(s.robot, 'cpd_node') | sim_time, remaps=remaps)
            self.graph.start_node(ROS_PACKAGE, 'belief_node', {
                'world': world, 'log': str(s.log), 'use_changepoints': s.use_changepoints, 'max_masters': s.max_masters,
                'exploration': s.exploration} | sim_time, remaps=remaps)
            self.graph.start_node(ROS_PACKAGE, 'oracle_node', {'backend': s.oracle, 'world': world}
                                  | wiring(s.robot, 'oracle_node') | sim_time, remaps=remaps,
                                  terminal=s.oracle == 'human')
            maxce = ({'world': world, 'strategy': s.strategy, 'objective': s.objective, 'max_actions': s.actions,
                      'candidates': s.candidates, 'seed': s.seed,
                      'source': s.oracle, 'exploration': s.exploration, 'observers': MONITORED_OBSERVERS}
                     | wiring(s.robot, 'maxce_node') | sim_time)
            if s.oracle == 'human':
                maxce['oracle_timeout'] = HUMAN_ORACLE_TIMEOUT
            if s.respawn:
                maxce['oracle_attempts'] = RESPAWN_ORACLE_ATTEMPTS
            return self.graph.start_node(ROS_PACKAGE, 'maxce_node', maxce, remaps=remaps)
        except (LookupError, OSError) as exc:
            raise ExploreError(str(exc)) from exc

    def run(self) -> dict[str, Any]:
        """Run to the end and return the record; raises ExploreError when a node fails or time runs out."""
        if self.settings.log.exists() and self.settings.log.stat().st_size > 0 and not self.settings.resume:
            raise ExploreError(f'{self.settings.log}: the observation log already holds observations; '
                               'choose a new --log, or --resume to continue the exploration it holds')
        remove_stale_journal(self.settings.log)
        self._monitor = ExploreMonitor(self.settings.namespace, self.settings.exploration,
                                       base=None if self.settings.resume else 0)
        self._crowding = Crowding(self._monitor.node, owned_names(self.settings.robot,
                                                                  use_changepoints=self.settings.use_changepoints))
        self._started = time.monotonic()
        try:
            maxce = self._start_graph()
            self._readiness = readiness = ReadinessWatch(self._monitor.node, [c.name for c in self.graph.children])
            deadline = time.monotonic() + self.settings.timeout
            while True:
                with held():        # a Ctrl-C ends the pass first: graph queries are rclpy calls too
                    self._monitor.spin(0.1)
                    self._catch_up()
                    self._print_readiness()
                    self._print_progress()
                    self._check_alone()
                    self._print_node_errors()
                    maxce = self._check_children(maxce)
                if maxce.process.poll() is not None:
                    break
                if time.monotonic() > deadline:
                    waiting = readiness.describe()
                    raise ExploreError(f'the exploration did not finish within {self.settings.timeout:g} s; '
                                       f'node logs in {self.settings.run_dir}'
                                       + (f'; not ready:\n{waiting}' if waiting else ''))
            if maxce.process.returncode != 0:
                raise ExploreError(f'maxce_node failed (exit status {maxce.process.returncode}):\n{maxce.tail()}')
            self._await_final_belief()
            self._check_alone()
            self._print_progress()
            self.graph.stop_all(timeout=10.0)     # the nodes write their rejection counts as they exit
            return self.record()
        finally:
            self.graph.stop_all(timeout=10.0)

    def _await_final_belief(self) -> None:
        """Spin until the latest belief holds every logged observation (at most FINAL_WAIT), then take the log's
        observations this monitor never received.

        belief_node logs an observation before it publishes the belief that holds it, so the log says how many
        the final belief must hold; on a slow link the last ones may still be on their way when maxce_node ends.
        """
        monitor = self._monitor
        assert monitor is not None
        logged = self._logged()

        def caught_up() -> bool:
            return monitor.latest is not None and monitor.latest.observations >= len(logged)

        end = time.monotonic() + FINAL_WAIT
        while not caught_up() and time.monotonic() < end:
            monitor.spin(0.1)
        if not caught_up():
            held = monitor.latest.observations if monitor.latest is not None else 0
            self.out.write(f'warning    the last belief received holds {held} of the {len(logged)} observations in '
                           f'{self.settings.log}: the record ends there\n')
            self.out.flush()
        self._take_from_log(logged)

    def _logged(self) -> Sequence[Observation]:
        """The observations in belief_node's log (up to any damage at its end)."""
        return read_observation_log(self.settings.log).observations if self.settings.log.exists() else ()

    def _catch_up(self) -> None:
        """Take from the log what the latest belief holds but the monitor never received.

        Observations are volatile: those maxce_node published before this monitor's subscription matched
        its publisher reach belief_node only; without them every later step would print the wrong belief.
        """
        monitor = self._monitor
        if (monitor is not None and monitor.latest is not None and not monitor.reset_seen
                and monitor.latest.observations > monitor.base + len(monitor.observations)):
            self._take_from_log(self._logged())

    def _take_from_log(self, logged: Sequence[Observation]) -> None:
        """Complete the monitor's observations from `logged`, say so, and keep printed steps printed."""
        monitor = self._monitor
        if monitor is None or monitor.reset_seen or not monitor.beliefs:    # no belief yet: where this run starts
            return                                                             # in a resumed log is not known
        printed = {observation_identity(m) for m in monitor.observations[:self._printed]}
        taken = monitor.complete_from(logged)
        if not taken:
            return
        self._printed = next((i for i, m in enumerate(monitor.observations) if observation_identity(m) not in printed),
                             len(monitor.observations))
        steps = ', '.join(str(o.step) for o in taken)
        self.out.write(f'note       {len(taken)} observation(s) (step {steps}) reached belief_node but not this '
                       f'monitor: taken from {self.settings.log}\n')
        self.out.flush()

    def _check_alone(self) -> None:
        """Stop the run (ExploreError) when another graph is on this one's names: a second owner of a topic or
        action of this graph, or messages of another exploration (see jointdep_ros.crowding)."""
        monitor = self._monitor
        if monitor is None:
            return
        problems = self._crowding.problems() if self._crowding is not None else []
        problems += [f'{count} message{"s" if count != 1 else ""} of another exploration than '
                     f'{self.settings.exploration!r} on {monitor.node.resolve_topic_name(topic)}'
                     for topic, count in monitor.foreign_topics.items()]
        if problems:
            raise ExploreError(crowded_message(problems, domain=monitor.context.get_domain_id(),
                                               namespace=self.settings.namespace))

    def _print_node_errors(self) -> None:
        """Show on the console each error a node of the graph logged (otherwise only in its own log)."""
        monitor = self._monitor
        if monitor is None:
            return
        on_console = ('oracle_node: ',) if self.settings.oracle == 'human' else ()     # said there already
        for line in monitor.node_errors[self._errors_printed:]:
            if not line.startswith(on_console):
                self.out.write(f'error      {line}\n')
        if len(monitor.node_errors) > self._errors_printed:
            self._errors_printed = len(monitor.node_errors)
            self.out.flush()

    def _check_children(self, maxce: Child) -> Child:
        """Restart (with --respawn, up to its budget) or report a node that died; the maxce_node Child to watch."""
        for child in self.graph.exited():
            status = child.process.returncode
            if child is maxce and status == 0:
                continue
            used = sum(1 for restart in self.restarts if restart['node'] == child.name)
            if used >= self.settings.respawn:
                budget = f' (restarted {used} times already)' if self.settings.respawn else ''
                raise ExploreError(f'{child.name} stopped (exit status {status}) during the exploration{budget}:\n'
                                   f'{child.tail()}')
            self._take_from_log(self._logged())     # the log, not what the monitor happened to receive by now
            if self._crowding is not None:
                self._crowding.forget(child.name)
            observations = len(self._monitor.observations) if self._monitor is not None else 0
            restarted = self.graph.restart(child)
            self._ended.append(child)
            self.restarts.append({'node': child.name, 'exit_status': status, 'observations': observations,
                                  'after_s': round(time.monotonic() - self._started, 3),
                                  'log': str(restarted.log) if restarted.log is not None else None})
            self.out.write(f'respawn    {child.name} died (exit status {status}) after {observations} observations; '
                           f'restarted it ({used + 1} of {self.settings.respawn}), log {restarted.log}\n')
            self.out.flush()
            if child is maxce:
                maxce = restarted
        return maxce

    def stop(self) -> None:
        """Stop every node (SIGINT, then SIGKILL after 10 s) and the monitor; safe to call twice."""
        self.graph.stop_all(timeout=10.0)
        if self._monitor is not None:
            self._monitor.close()
            self._monitor = None

    # --- showing -------------------------------------------------------------------------------
    def _print_readiness(self) -> None:
        """Say each change of a node's readiness (its latched ~/ready): ready, or what it waits for."""
        watch = self._readiness
        if watch is None:
            return
        for name, msg in watch.latest.items():
            if msg is None or self._readiness_shown.get(name) == (msg.ready, tuple(msg.waiting_for)):
                continue
            self._readiness_shown[name] = (msg.ready, tuple(msg.waiting_for))
            waiting = '; '.join(msg.waiting_for)
            self.out.write(f'ready      {name}\n' if msg.ready else f'waiting    {name}: {waiting}\n')
            self.out.flush()

    def _print_progress(self) -> None:
        monitor = self._monitor
        if monitor is None:
            return
        while self._printed < len(monitor.observations):
            belief_msg = monitor.latest if monitor.reset_seen else monitor.after(self._printed)
            if belief_msg is None:
                return
            observation = monitor.observations[self._printed]
            wanted = monitor.count_after(self._printed)
            if not monitor.reset_seen and belief_msg.observations > wanted and not self._lost_shown:
                self._lost_shown = True
                self.out.write(f'warning    the beliefs after observations {wanted}-{belief_msg.observations - 1} '
                               'were never received (belief_node died before this monitor heard them): those '
                               f'steps show the belief after {belief_msg.observations}\n')
            if observation.source == SWEEP:
                self.out.write(f'sweep      {observation.joint} '
                               f'{"is locked" if observation.locked else "moves"} at the start\n')
                self._printed += 1
                continue
            if observation.source in MOTION_SOURCES:
                self._printed += 1
                continue
            belief = belief_from_msg(belief_msg)
            action = monitor.actions.get(observation.step)
            moved = 'nothing'
            if action is not None:
                before = ({} if self._printed == 0 else
                          dict(zip(monitor.observations[self._printed - 1].names,
                                   monitor.observations[self._printed - 1].positions)))
                moved = ', '.join(f'{n} -> {t:.3f}' for n, t in zip(action.names, action.target)
                                  if abs(t - before.get(n, float('inf'))) > 1e-6) or 'nothing'
            failed = [o.joint for o in monitor.observations[:self._printed]
                      if o.step == observation.step and o.source == FAILED_MOTION]
            if failed:
                moved += f' (failed: {failed[0]} locked)'
            tops = ' | '.join(f'{j}: {m} {p:.2f}' for j, (m, p) in ((j, _top(b)) for j, b in belief.items()))
            self.out.write(f'step {observation.step:>3}/{self.settings.actions}  target {moved}  '
                           f'{observation.joint} {"locked" if observation.locked else "unlocked"}  '
                           f'entropy {belief_msg.entropy_sum:.3f}  {tops}\n')
            self.out.flush()
            self._printed += 1

    def structure_table(self, record: dict[str, Any]) -> str:
        """The learned master of every joint with its probability, next to the truth."""
        learned = record['final']['learned']
        width = max(len(j) for j in learned)
        lines = [f'{"joint":<{width}}  {"learned":<14} {"P":>5}  {"truth":<14} ok']
        for joint, entry in learned.items():
            lines.append(f'{joint:<{width}}  {entry["value"]:<14} {entry["probability"]:>5.2f}  '
                         f'{entry["truth"]:<14} {"yes" if entry["correct"] else "no"}')
        final = record['final']
        lines.append(f'correctly classified: {final["correct"]} of {final["joints"]}; entropy sum '
                     f'{final["entropy_sum"]:.3f} after {final["observations"]} observations')
        return '\n'.join(lines)

    # --- the record ----------------------------------------------------------------------------
    def partial_record(self) -> dict[str, Any]:
        """What a run that failed saw: the full record if it can be built, else its observations and last belief."""
        try:
            return self.record()
        except ExploreError:
            pass
        monitor = self._monitor
        observations = [] if monitor is None else [
            {'step': o.step, 'index': o.index, 'joint': o.joint, 'locked': o.locked, 'source': o.source,
             'positions': dict(zip(o.names, o.positions))} for o in monitor.observations]
        last = None if monitor is None or not monitor.beliefs else monitor.beliefs[max(monitor.beliefs)]
        return {'world': self.world.name, 'strategy': self.settings.strategy, 'seed': self.settings.seed,
                'exploration': self.settings.exploration, 'truth': dict(self.truth), 'restarts': list(self.restarts),
                'node_errors': [] if monitor is None else list(monitor.node_errors),
                'foreign_messages': 0 if monitor is None else monitor.foreign,
                'rejections': self.rejections(),
                'observations': observations,
                'final': None if last is None else {'belief': belief_from_msg(last), 'observations': last.observations,
                                                    'correct': count_correct(belief_from_msg(last), self.truth)}}

    def record(self) -> dict[str, Any]:
        """`{"world", "strategy", "truth", "initial", "steps": [...], "final"}` from what the monitor saw."""
        monitor = self._monitor
        if monitor is None or not monitor.beliefs:
            raise ExploreError('no belief was published')
        truth = self.truth
        steps: list[dict[str, Any]] = []
        latencies: list[float] = []
        failed: dict[int, str] = {}
        swept = sum(1 for o in monitor.observations if o.source == SWEEP)
        for index, observation in enumerate(monitor.observations):
            if observation.source == SWEEP:
                continue
            if observation.source in MOTION_SOURCES:
                if observation.source == FAILED_MOTION:
                    failed[observation.step] = observation.joint
                continue
            belief_msg = monitor.latest if monitor.reset_seen else monitor.after(index)
            if belief_msg is None:
                raise ExploreError(f'no belief after observation {index + 1} was published')
            belief = belief_from_msg(belief_msg)
            action = monitor.actions.get(observation.step)
            entry: dict[str, Any] = {
                'step': observation.step, 'query_joint': observation.joint,
                'target': dict(zip(action.names, action.target)) if action is not None else {},
                'moved': list(action.moved) if action is not None else [],
                'outcome': _outcome(action), 'score': action.score if action is not None else None,
                'plan': ([[j, t] for j, t in zip(action.plan_names, action.plan_targets)] if action is not None
                         else []),
                'reached': dict(zip(observation.names, observation.positions)),
                'locked': observation.locked, 'failed_motion': failed.get(observation.step),
                'belief': belief, 'entropy_sum': belief_msg.entropy_sum,
                'correct': count_correct(belief, truth)}
            if action is not None and monitor.arrivals[index] is not None:
                entry['latency_s'] = _seconds(observation.header.stamp) - _seconds(action.header.stamp)
                latencies.append(entry['latency_s'])
            steps.append(entry)
        initial_msg = monitor.after(swept - 1)
        if initial_msg is None:
            raise ExploreError(f'no belief after the {swept} observations of the initial sweep was published')
        initial = belief_from_msg(initial_msg)
        last_msg = monitor.latest if monitor.latest is not None else initial_msg
        final = belief_from_msg(last_msg)
        learned = {}
        for joint, posterior in final.items():
            value, probability = _top(posterior)
            true_value = truth[joint]
            learned[joint] = {'value': value, 'probability': probability, 'truth': true_value,
                              'correct': posterior.get(true_value, 0.0) >= 0.5}
        observed = {o.step for o in monitor.observations if o.source not in (*MOTION_SOURCES, SWEEP)}
        return {
            'world': self.world.name, 'robot': str(self.settings.robot), 'strategy': self.settings.strategy,
            'use_changepoints': self.settings.use_changepoints, 'seed': self.settings.seed,
            'exploration': self.settings.exploration, 'truth': dict(truth),
            'initial': {'belief': initial, 'entropy_sum': initial_msg.entropy_sum, 'swept': swept,
                        'moved_by_sweep': [o.joint for o in monitor.observations if o.source == SWEEP and not o.locked],
                        'correct': count_correct(initial, truth)},
            'steps': steps,
            'restarts': list(self.restarts),
            'node_errors': list(monitor.node_errors),
            'foreign_messages': monitor.foreign,
            'rejections': self.rejections(),
            'borders': {joint: {'lower': m.lower, 'upper': m.upper, 'bin_width': m.bin_width, 'motions': m.motions,
                                'border_probability': [float(b) for b in m.border_probability]}
                        for joint, m in sorted(monitor.segments.items())},
            'final': {'belief': final, 'entropy_sum': last_msg.entropy_sum, 'correct': count_correct(final, truth),
                      'joints': len(truth), 'observations': len(monitor.observations), 'learned': learned,
                      'skipped_steps': sorted(set(range(1, self.settings.actions + 1)) - observed),
                      'latency_s': {'mean': sum(latencies) / len(latencies) if latencies else None,
                                    'max': max(latencies) if latencies else None},
                      'log': str(self.settings.log), 'real_time_factor': self._real_time_factor()},
        }

    def rejections(self) -> dict[str, dict[str, int]]:
        """The inputs each node refused, per kind, as written in its log at exit ({} while the graph runs)."""
        return rejections_at_exit([*self._ended, *self.graph.children])

    def _real_time_factor(self) -> float | None:
        """Simulated seconds per wall second from the first to the last observation (stamps vs arrivals)."""
        monitor = self._monitor
        if monitor is None:
            return None
        received = [(_seconds(m.header.stamp), t)
                    for m, t in zip(monitor.observations, monitor.arrivals) if t is not None]
        if len(received) < 2:
            return None
        wall = received[-1][1] - received[0][1]
        return (received[-1][0] - received[0][0]) / wall if wall > 0 else None
