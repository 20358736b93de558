"""The one owner of the dependency posterior: logs every observation (fsynced) before publishing the belief.

Every change (an observation, a segmentation, a reset) and the start publish a new revision of the
belief, numbered by the log's `Revisions` (higher than any published before for the same log, also
across restarts): on jointdep/belief/latest only the latest (keep-last 1: a late joiner gets the
current belief at once), on jointdep/belief every revision (BELIEF_HISTORY kept: a recorder that
matches late still gets the whole run).
"""

from __future__ import annotations

from pathlib import Path

from rclpy.node import Node
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from jointdep_core.belief import DEFAULT_ALPHA, Belief, BeliefError
from jointdep_core.observation_log import (LogWorld, LogWorldError, ObservationLogError, append_observations,
                                           open_log, read_resets, reset_log)
from jointdep_core.observations import (Identity, Observation, ObservationError, format_identity,
                                        observation_identity, resume_point)
from jointdep_core.revisions import Revisions
from jointdep_core.segments import Segmentation
from jointdep_core.world import World, load_world
from jointdep_msgs.msg import DependencyBelief, JointSegmentation, LockingObservation
from jointdep_msgs.srv import GetBeliefState
from jointdep_node.names import BELIEF, BELIEF_LATEST, BELIEF_MARKERS, BELIEF_STATE, OBSERVATIONS, RESET, SEGMENTS
from jointdep_node.parameters import Spec, declare_all, integer_at_least, non_empty, positive, topic_name
from jointdep_node.qos import BELIEF_HISTORY, observation_qos, service_qos, state_qos
from jointdep_node.readiness import Readiness
from jointdep_node.rejections import WARN_PERIOD, Rejections
from jointdep_node.spinning import StopNode, spin_node
from jointdep_ros.conversions import belief_to_msg, observation_to_msg, same_segmentation, segmentation_to_msg
from jointdep_ros.markers import belief_markers
from jointdep_ros.validation import JointRules, Rejection, RejectionKind, validate_observation, validate_segmentation

__all__ = ['PARAMETERS', 'BeliefNode', 'main']



# Every parameter of the node, with its default and check (config/*.yaml and the launch file use these).
PARAMETERS: dict[str, Spec] = {
        'world': Spec('pr2_cabinet', 'built-in world name or world YAML file (joints, limits, positions)',
                      non_empty, read_only=True),
        'log': Spec('~/.ros/jointdep_observations.jsonl', 'observation log (JSON lines); reloaded at start',
                    non_empty, read_only=True),
        'use_changepoints': Spec(True, 'use /jointdep/segments (else the constant baseline)', read_only=True),
        'alpha_unlocked': Spec(DEFAULT_ALPHA[0], 'Dirichlet parameter of the unlocked state of a master set\'s '
                               'segment', positive, read_only=True),
        'alpha_locked': Spec(DEFAULT_ALPHA[1], 'Dirichlet parameter of the locked state of a master set\'s segment',
                             positive, read_only=True),
        'max_masters': Spec(2, 'largest master set a hypothesis names: 1 = the paper\'s model, 2 = pairs too',
                            integer_at_least(1), read_only=True),
        'marker_frame': Spec('world', 'frame of the belief markers', non_empty),
        'marker_threshold': Spec(0.1, 'draw an arrow for masters at least this probable', positive),
        'warn_period': WARN_PERIOD,
        'segments_topic': Spec(SEGMENTS, 'segmentations from the change-point node', topic_name, read_only=True),
        'exploration': Spec('', 'id of the exploration whose observations are taken ("": any); others are '
                            'ignored with a warning', read_only=True),
}

class BeliefNode(Node):
    """Subscribes observations and segments, persists, updates the core Belief, publishes it."""

    def __init__(self) -> None:
        super().__init__('belief_node')
        params = declare_all(self, PARAMETERS)
        self.world: World = load_world(params['world'])
        self._settings = {'use_changepoints': bool(params['use_changepoints']),
                          'alpha': (float(params['alpha_unlocked']), float(params['alpha_locked'])),
                          'max_masters': int(params['max_masters'])}
        self.log_path = Path(params['log']).expanduser().resolve()
        self.exploration = str(params['exploration'])
        self.rejections = Rejections.of(self)
        self._rules = JointRules.from_world(self.world)
        self._observation_topic = OBSERVATIONS
        self._segments_topic = str(params['segments_topic'])
        self._segmentations: dict[str, Segmentation] = {}
        self._motions: dict[str, int] = {}
        self._belief = Belief(self.world, **self._settings)
        self._seen: set[Identity] = set()     # observation_identity of each one held
        self._bins = {name: self._belief.segmentation(name).bins for name in self.world.names}
        self._belief_pub = self.create_publisher(DependencyBelief, BELIEF, state_qos(BELIEF_HISTORY))
        self._latest_pub = self.create_publisher(DependencyBelief, BELIEF_LATEST, state_qos())
        self._marker_pub = self.create_publisher(MarkerArray, BELIEF_MARKERS, state_qos())
        self._load()
        self.create_subscription(JointSegmentation, params['segments_topic'], self._on_segmentation,
                                 state_qos(64))
        self.create_subscription(LockingObservation, OBSERVATIONS, self._on_observation, observation_qos())
        self.create_service(Trigger, RESET, self._on_reset, qos_profile=service_qos())
        self.create_service(GetBeliefState, BELIEF_STATE, self._on_state, qos_profile=service_qos())
        self._publish()
        self._readiness = Readiness(self)      # its log loaded and its belief out: nothing else to wait for

    def _load(self) -> None:
        """Open the log durably; a folder that cannot be written, or a log of another world, stops the start."""
        try:
            loaded = open_log(self.log_path, LogWorld.of(self.world))
        except LogWorldError as exc:
            raise LogWorldError(f'{exc}; give the world it was written for (parameter world), or another log '
                                '(parameter log) for a new exploration') from exc
        self.epoch = loaded.epoch
        self._revisions = Revisions(self.log_path)
        self._cleared = set(loaded.cleared)
        if loaded.damage is not None:
            self.get_logger().warning(f'{loaded.damage}; reloaded the log up to it')
        if loaded.finished_reset is not None:
            self.get_logger().warning(f'finished reset {loaded.finished_reset.epoch} that a crash interrupted')
        for problem in loaded.problems:
            self.get_logger().warning(f'skipped: {problem}')
        for observation in loaded.observations:
            problem = self._problem(observation)
            if problem is not None:
                self.get_logger().warning(f'{self.log_path}: skipped observation {format_identity(observation)}: '
                                          f'{problem}')
                continue
            self._belief.add(observation)
            self._seen.add(observation_identity(observation))
        self.get_logger().info(f'{"new" if loaded.created else "reloaded"} observation log {self.log_path}: '
                               f'{len(self._belief.observations)} observations, epoch {self.epoch}')

    def _problem(self, observation: Observation) -> str | None:
        """Why the belief cannot take the observation, or None."""
        try:
            self._belief.index(observation.joint)
            self._belief.config_vector(observation.positions)
        except BeliefError as exc:
            return str(exc)
        return None

    def _on_observation(self, msg: LockingObservation) -> None:
        observation = validate_observation(msg, self._rules)
        if isinstance(observation, Rejection):
            self.rejections.reject(self._observation_topic, observation)
            return
        if self.exploration and observation.exploration != self.exploration:
            self.rejections.reject(self._observation_topic, Rejection(
                RejectionKind.OTHER_EXPLORATION, f'exploration: observation of step {observation.step} belongs to '
                f'exploration {observation.exploration!r}, not {self.exploration!r}'))
            return
        identity = observation_identity(observation)
        if identity in self._seen:
            self.get_logger().debug(f'observation {format_identity(observation)} is already in the log')
            return
        if identity in self._cleared:
            self.rejections.reject(self._observation_topic, Rejection(
                RejectionKind.CLEARED, f'observation {format_identity(observation)} was cleared by a reset: '
                'not used again'))
            return
        problem = self._problem(observation)
        if problem is not None:
            self.rejections.reject(self._observation_topic, Rejection(
                RejectionKind.OUT_OF_RANGE, f'observation {format_identity(observation)}: {problem}'))
            return
        try:
            append_observations(self.log_path, [observation])
        except ObservationError as exc:
            # evidence that is not logged would be lost on a restart: the exploration stops here, and goes on
            # (--resume) from the log once it can be written again
            raise StopNode(1, f'observation {format_identity(observation)} not logged, so not used: {exc}; make '
                           f'{self.log_path.parent} writable (free space, remount read-write) and continue the '
                           'exploration from its log (jointdep explore --resume)') from exc
        self._seen.add(identity)
        self._belief.add(observation)
        self._publish()

    def _on_segmentation(self, msg: JointSegmentation) -> None:
        if not self._settings['use_changepoints']:
            return
        segmentation = validate_segmentation(msg, self._bins)
        if isinstance(segmentation, Rejection):
            self.rejections.reject(self._segments_topic, segmentation)
            return
        if (same_segmentation(self._segmentations.get(segmentation.joint), segmentation)
                and self._motions.get(segmentation.joint) == msg.motions):
            return
        self._motions[segmentation.joint] = int(msg.motions)
        self._segmentations[segmentation.joint] = segmentation
        self._belief.set_segmentation(segmentation)
        self._publish()

    def _on_reset(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """Archive the log durably and start over from the prior (the segmentations are kept)."""
        try:
            reset = reset_log(self.log_path)
            self._cleared = set(read_resets(self.log_path).cleared)
        except ObservationLogError as exc:
            response.success, response.message = False, f'cannot reset: {exc}'
            self.get_logger().error(response.message)
            return response
        self._belief = Belief(self.world, segmentations=self._segmentations, **self._settings)
        self._seen.clear()
        self.epoch = reset.epoch
        self._publish()
        response.success = True
        response.message = f'new log {self.log_path} (epoch {reset.epoch}); the old one is {reset.archive}'
        self.get_logger().info(response.message)
        return response

    def _on_state(self, _request: GetBeliefState.Request,
                  response: GetBeliefState.Response) -> GetBeliefState.Response:
        """Everything the belief is computed from, at the revision last published."""
        response.revision, response.epoch, response.exploration = self.revision, self.epoch, self.exploration
        response.next_step = resume_point(self._belief.observations, self.exploration, self._cleared) or 0
        response.use_changepoints = bool(self._settings['use_changepoints'])
        response.alpha_unlocked, response.alpha_locked = self._belief.alpha
        response.max_masters = int(self._settings['max_masters'])
        response.observations = [observation_to_msg(o) for o in self._belief.observations]
        response.segmentations = [segmentation_to_msg(self._belief.segmentation(name)) for name in self.world.names
                                  if name in self._segmentations]
        for msg in response.segmentations:
            msg.motions = self._motions.get(msg.joint, 0)
        return response

    @property
    def revision(self) -> int:
        """The revision last published."""
        return self._revisions.last

    def _publish(self) -> None:
        """A new revision of the belief: on both belief topics, and as markers."""
        stamp = self.get_clock().now().to_msg()
        msg = belief_to_msg(self._belief, stamp)
        msg.revision, msg.epoch, msg.exploration = self._next_revision(), self.epoch, self.exploration
        self._belief_pub.publish(msg)
        self._latest_pub.publish(msg)
        self._marker_pub.publish(belief_markers(
            self.world, self._belief.posteriors(), frame=str(self.get_parameter('marker_frame').value),
            stamp=stamp, threshold=float(self.get_parameter('marker_threshold').value)))
        top = {name: max(p.items(), key=lambda item: item[1]) for name, p in self._belief.posteriors().items()}
        self.get_logger().info(
            f'belief after {msg.observations} observations: '
            + ', '.join(f'{n} <- {m} {p:.2f}' for n, (m, p) in top.items())
            + f'; entropy sum {msg.entropy_sum:.3f}')

    def _next_revision(self) -> int:
        """The next revision; a revision record that cannot be written stops the node (it could go back)."""
        try:
            return self._revisions.next()
        except ObservationLogError as exc:
            raise StopNode(1, f'{exc}; make {self.log_path.parent} writable and start belief_node again') from exc


def main(args: list[str] | None = None) -> int:
    """Run the belief node until Ctrl-C."""
    return spin_node('belief_node', BeliefNode, args)
