"""fake_pr2: the simulated robot: joint states, the wrist F/T stream, MoveJoints, ground truth, and /clock.

Physics runs in whole joint-state periods (ticks, see ticks.py) from a wall-clock timer: `rate` ticks'
worth of simulated time per second of wall time (1 = real time, as on a robot; 10 = ten times faster),
and /clock carries the simulated time, so every node started with `use_sim_time` runs on it. The
wrench samples of every physics step are published, stamped with their own simulated time, whenever
someone subscribes to the wrench topic. One single-threaded executor runs every callback, so motions
start and queries are answered between physics batches; a goal's execute callback awaits the motion's
end, which the physics timer notices (it also sends the feedback and carries out a cancel).

MoveJoints (jointdep_node.moves): a goal that is malformed, outside the limits or sent while another
motion is underway is rejected at the goal response, its reason published on the action's refusals
topic, and nothing moves; an accepted goal ends REACHED, BLOCKED (a joint held by a lock did not reach
its target) or CANCELLED (the joint stops where it is). With the whole PR2 every goal is rejected: the
arm moves the furniture (arm_mover).

With `state_file`, the configuration is saved after every motion and restored at start, so a restarted
fake_pr2 does not teleport the furniture back to its limits.

Signs: the wrench is the one the hand applies to the grasped part, in `wrench_frame`; the effort on
joint_states is that wrench projected on the driven joint (0 for the others).
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from geometry_msgs.msg import WrenchStamped
from jointdep_core.explorer import MotionOutcome
from jointdep_core.world import load_world
from rclpy.action.server import ServerGoalHandle
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState

from jointdep_msgs.action import MoveJoints
from jointdep_msgs.srv import QueryLockingState
from jointdep_node.moves import GoalRules, MoveServer, Refusal, finish, refusal
from jointdep_node.names import CLOCK, JOINT_STATES, SIM_LOCKING_STATE, SIM_MOVE, WRENCH
from jointdep_node.parameters import Spec, at_least, declare_all, finite, non_empty, positive, topic_name
from jointdep_node.qos import JOINT_STATE_DEPTH, WRENCH_DEPTH, service_qos
from jointdep_node.readiness import Readiness
from jointdep_node.rejections import WARN_PERIOD, Rejections
from jointdep_node.spinning import spin_node
from jointdep_sim.errors import SimulationError
from jointdep_sim.pr2_parameters import PR2_PARAMETERS
from jointdep_sim.simulation import Simulation, WrenchSamples
from jointdep_sim.ticks import Ticker, idle_every

if TYPE_CHECKING:
    from jointdep_sim.pr2_fake import Pr2Fake

__all__ = ['PARAMETERS', 'FakePr2', 'main']

# Publisher histories: reliable readers that fall behind (1 kHz of joint states at 10 x real time) must
# not lose samples, so the writer keeps several seconds of wall time of each stream.
_MAX_TICKS = 200     # at most this many ticks per timer callback, so goals and queries are served in between


def _triple(value: Any) -> str | None:
    """Three finite numbers."""
    if not isinstance(value, (list, tuple)) or len(value) != 3 or any(finite(v) for v in value):
        return 'need three finite numbers'
    return None


# Every parameter, with its default and check. Noise and bias may change while running.
PARAMETERS: dict[str, Spec] = {
    'world': Spec('pr2_cabinet', 'built-in world name or path of a world YAML file', non_empty, read_only=True),
    'seed': Spec(0, 'seed of the sensor noise', read_only=True),
    'rate': Spec(1.0, 'simulated seconds per wall second (1: real time; 10: ten times faster)', positive,
                 read_only=True),
    'joint_states_topic': Spec(JOINT_STATES, 'sensor_msgs/JointState of the furniture joints', topic_name,
                               read_only=True),
    'wrench_topic': Spec(WRENCH, 'geometry_msgs/WrenchStamped of the wrist F/T sensor', topic_name,
                         read_only=True),
    'wrench_frame': Spec('r_wrist_roll_link', 'frame_id of the wrench', non_empty, read_only=True),
    'move_action': Spec(SIM_MOVE, 'jointdep_msgs/action/MoveJoints served', topic_name,
                        read_only=True),
    'locking_state_service': Spec(SIM_LOCKING_STATE, 'jointdep_msgs/srv/QueryLockingState served',
                                  topic_name, read_only=True),
    'state_file': Spec('', 'JSON file the configuration is saved to after every motion and restored from at '
                       'start ("": start at the lower limits)', read_only=True),
    'idle_state_rate': Spec(100.0, 'joint state messages per simulated second while no motion runs [Hz]: 100 (every '
                            'tick, as a PR2) or a divisor of it; 10 keeps fast simulations cheap for subscribers',
                            positive, read_only=True),
    'feedback_rate': Spec(10.0, 'MoveJoints feedback messages per wall second [Hz]', positive, read_only=True),
    'physics_period': Spec(0.01, 'wall time between physics batches [s]', positive, read_only=True),
    'clock_period': Spec(0.02, 'wall time between /clock messages [s] (every node with use_sim_time reads them)',
                         positive, read_only=True),
    'force_limit': Spec(40.0, "the arm's force limit on prismatic joints [N]", positive, read_only=True),
    'torque_limit': Spec(4.0, "the arm's torque limit on revolute joints [N m]", positive, read_only=True),
    'force_noise': Spec(0.05, 'standard deviation of each force component [N]', at_least(0.0)),
    'torque_noise': Spec(0.002, 'standard deviation of each torque component [N m]', at_least(0.0)),
    'force_bias': Spec([0.0, 0.0, 0.0], 'constant offset of the force [N]', _triple),
    'torque_bias': Spec([0.0, 0.0, 0.0], 'constant offset of the torque [N m]', _triple),
    'warn_period': WARN_PERIOD,
    **PR2_PARAMETERS,    # robot: gripper | pr2 (the whole PR2, see pr2_fake.py) and the PR2's own topics
}
_NOISE = ('force_noise', 'torque_noise', 'force_bias', 'torque_bias')


class _Motion:
    """An accepted goal's motion: its goal, the joints it names, when feedback was last sent; `ended` ends with
    whether it was cancelled."""

    def __init__(self, goal: ServerGoalHandle, names: list[str], now: float) -> None:
        self.goal, self.names, self.fed = goal, names, now
        self.ended = Future()

    def end(self, *, cancelled: bool) -> None:
        """The motion is over (once)."""
        if not self.ended.done():
            self.ended.set_result(cancelled)


class FakePr2(Node):
    """The simulated PR2 and furniture of one world, at `rate` times real time."""

    def __init__(self) -> None:
        super().__init__('fake_pr2')
        values = declare_all(self, PARAMETERS)
        self.add_on_set_parameters_callback(self._on_set)
        self.rejections = Rejections.of(self)
        world = load_world(values['world'])
        self._state_file = Path(values['state_file']).expanduser() if values['state_file'] else None
        start = self._restored(world.names)
        self._pr2: Pr2Fake | None = None
        if values['robot'] == 'pr2':
            from jointdep_sim.pr2_fake import Pr2Fake   # the whole PR2 (pybullet's PR2, scipy): only when asked for
            self._pr2 = Pr2Fake(self, world, values, self._stamp, self.rejections, start)
        if self._pr2 is not None:
            self._sim, self._ticker = self._pr2.simulation, self._pr2.ticker   # type: ignore[assignment]
        else:
            self._sim = Simulation(world, seed=values['seed'], force_noise=values['force_noise'],
                                   torque_noise=values['torque_noise'], force_bias=values['force_bias'],
                                   torque_bias=values['torque_bias'], force_limit=values['force_limit'],
                                   torque_limit=values['torque_limit'], configuration=start)
            self._ticker = Ticker(self._sim, idle_every=idle_every(float(values['idle_state_rate'])))
        self._closed = False
        self._frame = values['wrench_frame']
        self._rate = float(values['rate'])
        self._feedback_period = 1.0 / float(values['feedback_rate'])
        self._motion: _Motion | None = None     # the accepted goal's motion, until its end is noticed
        self._accepted = False     # a goal was accepted: others are refused busy until it has ended
        self._rules = GoalRules.of_world(world)
        self._epoch_ns = self.get_clock().now().nanoseconds   # simulated time 0 is the wall time at start
        self._joint_states = self.create_publisher(JointState, values['joint_states_topic'], JOINT_STATE_DEPTH)
        self._wrenches = self.create_publisher(WrenchStamped, values['wrench_topic'], WRENCH_DEPTH)
        self._clock_pub = self.create_publisher(ClockMsg, CLOCK, QoSProfile(depth=10,
                                                                          reliability=ReliabilityPolicy.BEST_EFFORT))
        self._server = MoveServer(self, values['move_action'], self._execute, self._decide)
        self.create_service(QueryLockingState, values['locking_state_service'], self._on_query,
                            qos_profile=service_qos())
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._started = time.monotonic()
        self._ticks = 0
        self._clock_period = float(values['clock_period'])
        self._clock_sent = -math.inf
        self.create_timer(float(values['physics_period']), self._tick, clock=self._wall)
        self._readiness = Readiness(self)      # the world is loaded and the servers are up: nothing to wait for
        self.get_logger().info(
            f"world {world.name} ({len(world.names)} joints) at {self._rate:g} x real time"
            f"{' from ' + str(self._state_file) if start else ''}: publishing {self._joint_states.topic_name} "
            f"at 100 Hz, {self._wrenches.topic_name} at 1 kHz and /clock; serving {values['move_action']} and "
            f"{values['locking_state_service']}")

    def _restored(self, names: tuple[str, ...]) -> dict[str, float] | None:
        """The configuration saved by an earlier run, or None; SimulationError if the file is unusable."""
        if self._state_file is None or not self._state_file.exists():
            return None
        try:
            saved = json.loads(self._state_file.read_text(encoding='utf-8'))
            config = {name: float(saved[name]) for name in names}
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise SimulationError(f'state_file {self._state_file}: cannot restore the configuration: {exc!r}; '
                                  'remove it to start at the lower limits') from exc
        return config

    def _save(self, config: dict[str, float]) -> None:
        """Write the configuration atomically to the state file, if there is one."""
        if self._state_file is None:
            return
        partial = self._state_file.with_suffix('.tmp')
        partial.write_text(json.dumps(config), encoding='utf-8')
        partial.replace(self._state_file)

    def _on_set(self, params: list[Any]) -> Any:
        """Noise and bias take effect at once (declare_all has checked the values)."""
        from rcl_interfaces.msg import SetParametersResult

        noise = {param.name: param.value for param in params if param.name in _NOISE}
        if noise and hasattr(self, '_sim'):
            current = {name: self.get_parameter(name).value for name in _NOISE}
            current.update(noise)
            self._sim.set_noise(**{name: (list(value) if name.endswith('bias') else float(value))
                                   for name, value in current.items()})
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------ physics and time

    def _tick(self) -> None:
        """Step the physics up to `rate` x the wall time elapsed and publish what it measured, then /clock."""
        due = int((time.monotonic() - self._started) * self._rate / self._ticker.period) - self._ticks
        if due > _MAX_TICKS:
            # behind: simulated time runs slower than asked; nothing is dropped
            self._started += (due - _MAX_TICKS) * self._ticker.period / self._rate
            due = _MAX_TICKS
        wrench = self._wrenches.get_subscription_count() > 0
        for _ in range(due):
            if self._closed:
                return
            tick = self._ticker.tick()
            self._ticks += 1
            if wrench:
                self._publish_wrenches(tick.wrench)
            if tick.publish:
                state = JointState()
                self._stamp(state.header, tick.t)
                state.name = list(self._sim.names)
                state.position, state.velocity, state.effort = (tick.position.tolist(), tick.velocity.tolist(),
                                                                tick.effort.tolist())
                self._joint_states.publish(state)
                if self._pr2 is not None:
                    self._pr2.topics.publish_truth(tick.t)
        now = time.monotonic()
        if self._motion is not None:
            self._watch(self._motion, now)
        if due and now - self._clock_sent >= self._clock_period:
            self._clock_sent = now
            clock = ClockMsg()
            self._stamp(clock, self._sim.time)
            self._clock_pub.publish(clock)

    def _watch(self, motion: _Motion, now: float) -> None:
        """After a physics batch: end the motion if it stopped or its cancel was asked for, else send feedback."""
        if motion.ended.done():
            return
        if motion.goal.is_cancel_requested:
            self._sim.cancel_move('cancelled by the client')
            motion.end(cancelled=True)
        elif not self._sim.moving:
            motion.end(cancelled=False)
        elif now - motion.fed >= self._feedback_period:
            motion.fed = now
            config = self._sim.configuration()
            motion.goal.publish_feedback(MoveJoints.Feedback(current=[config[n] for n in motion.names]))

    def _publish_wrenches(self, samples: WrenchSamples) -> None:
        """Publish every sample of the tick."""
        message = WrenchStamped()
        message.header.frame_id = self._frame
        force, torque = message.wrench.force, message.wrench.torque
        for k in range(len(samples)):
            self._stamp(message.header, float(samples.t[k]))
            force.x, force.y, force.z = samples.force[k].tolist()
            torque.x, torque.y, torque.z = samples.torque[k].tolist()
            self._wrenches.publish(message)

    def _stamp(self, message: Any, sim_time: float) -> None:
        """Stamp a header (or a Clock message) with the ROS time at simulated time `sim_time`."""
        stamp = message.stamp if hasattr(message, 'stamp') else message.clock
        stamp.sec, stamp.nanosec = divmod(self._epoch_ns + int(round(sim_time * 1e9)), 1_000_000_000)

    # ------------------------------------------------------------------ MoveJoints

    def _decide(self, goal: MoveJoints.Goal) -> Refusal | None:
        """Why a goal is rejected (jointdep_node.moves.refusal), or None: then it is accepted and others are busy."""
        if self._pr2 is not None:
            return Refusal(MotionOutcome.REJECTED_INVALID, self._pr2.goal_problem())
        refused = refusal(goal, self._rules, busy=self._accepted)
        if refused is None:
            self._accepted = True
        return refused

    async def _execute(self, goal: ServerGoalHandle) -> MoveJoints.Result:
        """Carry out one accepted goal; see the module docstring for its outcomes."""
        request = goal.request
        names, positions = list(request.names), list(request.positions)
        try:
            self._sim.begin_move(dict(zip(names, positions, strict=True)), max_velocity=request.max_velocity or None)
            self._motion = _Motion(goal, names, time.monotonic())
            cancelled = await self._motion.ended
            result = self._sim.result
            config = self._sim.configuration()
        finally:
            self._motion = None
            self._accepted = False
        self._save(config)
        reached = result is not None and result.reached
        message = result.message if result is not None else 'no result'
        outcome = (MotionOutcome.CANCELLED if cancelled else MotionOutcome.REACHED if reached
                   else MotionOutcome.BLOCKED)
        self.get_logger().info(f'MoveJoints {dict(zip(names, positions, strict=True))}: '
                               f'{"reached" if reached else "not reached"} {message}'.rstrip())
        return finish(goal, outcome, [config[n] for n in names], message)

    # ------------------------------------------------------------------ ground truth

    def _on_query(self, request: QueryLockingState.Request,
                  response: QueryLockingState.Response) -> QueryLockingState.Response:
        """Whether the joint is locked at the current configuration, with that configuration."""
        config = self._sim.configuration()
        try:
            response.locked = self._sim.locked(request.joint)
            response.success = True
        except SimulationError as exc:
            response.success, response.message = False, str(exc)
        if self._pr2 is None:      # robot pr2: only the locking state; the configuration is the robot's to feel
            response.names = list(config)
            response.positions = list(config.values())
        return response

    def destroy_node(self) -> None:
        """Close the physics clients too; a physics batch still running stops at its next tick."""
        if hasattr(self, '_sim'):
            self._closed = True
            self._sim.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Run the node until Ctrl-C; a bad world file or parameter value is logged and the exit status is 2."""
    return spin_node('fake_pr2', FakePr2, args)
