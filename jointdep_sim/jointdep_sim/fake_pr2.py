"""fake_pr2: the simulated robot in real time: joint states, the wrist F/T stream, MoveJoints, ground truth.

Physics runs in a timer every `physics_period` seconds, as many 1 kHz steps as wall time asks for,
and every sample of the batch is published on the wrench topic (stamped with its own simulated
time), so the stream keeps its rate while Python only wakes up at 100 Hz. Goals and services run
in a reentrant callback group on a multi-threaded executor; one lock guards the simulation.

MoveJoints: every goal is accepted (an action rejection carries no text). A goal with an unknown
joint, a target outside the limits, names and positions of different lengths or a repeated joint
is then aborted at once with `reached = false` and a `message` naming the problem, which is what a
client reads. Only one motion runs at a time: a goal arriving during another one is aborted with
a message saying so. Cancelling stops the joint where it is (result: canceled, reached = false).

Signs: the wrench is the one the hand applies to the grasped part, in `wrench_frame`; the effort on
/joint_states is that wrench projected on the driven joint (0 for the others).
"""

from __future__ import annotations

import math
import sys
import threading
import time
from collections.abc import Sequence
from typing import Any

import rclpy
from geometry_msgs.msg import WrenchStamped
from jointdep_core.errors import JointdepError
from jointdep_core.world import load_world
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.action.server import ServerGoalHandle
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from jointdep_msgs.action import MoveJoints
from jointdep_msgs.srv import QueryLockingState
from jointdep_sim.errors import SimulationError
from jointdep_sim.simulation import Simulation, WrenchSamples

__all__ = ['PARAMETERS', 'FakePr2', 'main']

_MAX_BATCH = 0.1    # at most this much simulated time per physics tick [s]; more is dropped as lag

# name -> (default, description, read-only). Noise and bias may change while running.
PARAMETERS: dict[str, tuple[Any, str, bool]] = {
    'world': ('pr2_cabinet', 'built-in world name or path of a world YAML file', True),
    'seed': (0, 'seed of the sensor noise', True),
    'joint_states_topic': ('/joint_states', 'sensor_msgs/JointState of the furniture joints', True),
    'wrench_topic': ('/ft/r_gripper_motor', 'geometry_msgs/WrenchStamped of the wrist F/T sensor', True),
    'wrench_frame': ('r_wrist_roll_link', 'frame_id of the wrench', True),
    'move_action': ('/fake_pr2/move_joints', 'jointdep_msgs/action/MoveJoints served', True),
    'locking_state_service': ('/fake_pr2/locking_state', 'jointdep_msgs/srv/QueryLockingState served', True),
    'joint_state_rate': (100.0, 'joint state messages per second [Hz]', True),
    'wrench_rate': (1000.0, 'wrench messages per second [Hz], at most the physics rate', True),
    'feedback_rate': (10.0, 'MoveJoints feedback messages per second [Hz]', True),
    'time_step': (0.001, 'physics time step [s]', True),
    'physics_period': (0.01, 'wall time between physics batches [s]', True),
    'force_limit': (40.0, "the arm's force limit on prismatic joints [N]", True),
    'torque_limit': (4.0, "the arm's torque limit on revolute joints [N m]", True),
    'force_noise': (0.05, 'standard deviation of each force component [N]', False),
    'torque_noise': (0.002, 'standard deviation of each torque component [N m]', False),
    'force_bias': ([0.0, 0.0, 0.0], 'constant offset of the force [N]', False),
    'torque_bias': ([0.0, 0.0, 0.0], 'constant offset of the torque [N m]', False),
}
_NOISE = ('force_noise', 'torque_noise', 'force_bias', 'torque_bias')
_RATES = ('joint_state_rate', 'wrench_rate', 'feedback_rate', 'time_step', 'physics_period',
          'force_limit', 'torque_limit')


def _problem(name: str, value: Any) -> str | None:
    """Why `value` is not acceptable for parameter `name`, or None."""
    if name in _RATES or name in ('force_noise', 'torque_noise'):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            return 'need a finite number'
        if value < 0.0 or (name in _RATES and value == 0.0):
            return 'need a value > 0' if name in _RATES else 'need a value >= 0'
    if name in ('force_bias', 'torque_bias'):
        if len(value) != 3 or not all(math.isfinite(v) for v in value):
            return 'need three finite numbers'
    if name.endswith(('_topic', '_action', '_service')) and not str(value).startswith('/'):
        return 'need an absolute name starting with /'
    return None


class FakePr2(Node):
    """The simulated PR2 and furniture of one world, in real time."""

    def __init__(self) -> None:
        super().__init__('fake_pr2')
        self.add_on_set_parameters_callback(self._on_set)
        for name, (default, description, read_only) in PARAMETERS.items():
            self.declare_parameter(name, default, ParameterDescriptor(description=description,
                                                                      read_only=read_only))
        values = {name: self.get_parameter(name).value for name in PARAMETERS}
        for name, value in values.items():
            problem = _problem(name, value)
            if problem is not None:
                raise SimulationError(f'parameter {name}={value!r}: {problem}')
        if values['wrench_rate'] * values['time_step'] > 1.0 + 1e-9:
            raise SimulationError(f"parameter wrench_rate={values['wrench_rate']}: above the physics rate "
                                  f"{1.0 / values['time_step']:g} Hz")
        world = load_world(values['world'])
        self._sim = Simulation(world, seed=values['seed'], time_step=values['time_step'],
                               force_noise=values['force_noise'], torque_noise=values['torque_noise'],
                               force_bias=values['force_bias'], torque_bias=values['torque_bias'],
                               force_limit=values['force_limit'], torque_limit=values['torque_limit'])
        self._lock = threading.Lock()
        self._closed = False
        self._frame = values['wrench_frame']
        self._dt = values['time_step']
        self._every = max(1, round(1.0 / (values['wrench_rate'] * self._dt)))
        self._state_period = 1.0 / values['joint_state_rate']
        self._feedback_period = 1.0 / values['feedback_rate']
        self._next_state = self._state_period
        self._done: threading.Event | None = None
        self._lagged = 0
        self._joint_states = self.create_publisher(JointState, values['joint_states_topic'], 10)
        self._wrenches = self.create_publisher(WrenchStamped, values['wrench_topic'], 100)
        group = ReentrantCallbackGroup()
        self._server = ActionServer(self, MoveJoints, values['move_action'], self._execute,
                                    goal_callback=lambda _goal: GoalResponse.ACCEPT,
                                    cancel_callback=lambda _goal: CancelResponse.ACCEPT, callback_group=group)
        self.create_service(QueryLockingState, values['locking_state_service'], self._on_query,
                            callback_group=group)
        self._epoch_ns = self.get_clock().now().nanoseconds
        self._start = time.monotonic()
        self.create_timer(values['physics_period'], self._tick, callback_group=MutuallyExclusiveCallbackGroup())
        self.get_logger().info(
            f"world {world.name} ({len(world.names)} joints) in real time: {values['joint_states_topic']} at "
            f"{values['joint_state_rate']:g} Hz, {values['wrench_topic']} at {values['wrench_rate']:g} Hz; "
            f"serving {values['move_action']} and {values['locking_state_service']}")

    def _on_set(self, params: Sequence[Parameter]) -> SetParametersResult:
        """Check every set; noise and bias take effect at once."""
        for param in params:
            problem = _problem(param.name, param.value)
            if problem is not None:
                return SetParametersResult(successful=False, reason=f'{param.name}={param.value!r}: {problem}')
        noise = {param.name: param.value for param in params if param.name in _NOISE}
        if noise and hasattr(self, '_sim'):
            current = {name: self.get_parameter(name).value for name in _NOISE}
            current.update(noise)
            with self._lock:
                self._sim.set_noise(**{name: (list(value) if name.endswith('bias') else float(value))
                                       for name, value in current.items()})
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------ real-time physics

    def _tick(self) -> None:
        """Step the physics up to wall time and publish what it measured."""
        due = int((time.monotonic() - self._start) / self._dt) - round(self._sim.time / self._dt)
        cap = int(_MAX_BATCH / self._dt)
        if due > cap:
            self._lagged += due - cap
            self._start += (due - cap) * self._dt
            self.get_logger().warning(f'physics behind wall time: dropped {self._lagged} steps so far',
                                      throttle_duration_sec=5.0)
            due = cap
        while due > 0:
            with self._lock:
                if self._closed:
                    return
                # up to the next joint state time, so a late tick still publishes every state
                count = min(due, max(1, math.ceil((self._next_state - self._sim.time) / self._dt - 1e-6)))
                samples = self._sim.step(count)
                publish_state = self._sim.time >= self._next_state - 1e-9
                if publish_state:
                    self._next_state += self._state_period
                    positions, velocities, efforts = self._sim.joint_states()
                finished = self._done is not None and not self._sim.moving
            due -= count
            self._publish_wrenches(samples)
            if publish_state:
                state = JointState()
                self._stamp(state.header, float(samples.t[-1]))
                state.name = list(self._sim.names)
                state.position, state.velocity = positions.tolist(), velocities.tolist()
                state.effort = efforts.tolist()
                self._joint_states.publish(state)
            if finished and self._done is not None:
                self._done.set()

    def _publish_wrenches(self, samples: WrenchSamples) -> None:
        """Publish the samples whose step number is a multiple of the wrench decimation."""
        message = WrenchStamped()
        message.header.frame_id = self._frame
        force, torque = message.wrench.force, message.wrench.torque
        for k in range(-round(float(samples.t[0]) / self._dt) % self._every, len(samples), self._every):
            self._stamp(message.header, float(samples.t[k]))
            force.x, force.y, force.z = samples.force[k].tolist()
            torque.x, torque.y, torque.z = samples.torque[k].tolist()
            self._wrenches.publish(message)

    def _stamp(self, header: Any, sim_time: float) -> None:
        """Stamp `header` with the ROS time at simulated time `sim_time`."""
        total = self._epoch_ns + int(round(sim_time * 1e9))
        header.stamp.sec, header.stamp.nanosec = divmod(total, 1_000_000_000)

    # ------------------------------------------------------------------ MoveJoints

    def _execute(self, goal: ServerGoalHandle) -> MoveJoints.Result:
        """Carry out one goal; see the module docstring for what is aborted and why."""
        request = goal.request
        names, positions = list(request.names), list(request.positions)
        problem = None
        if len(names) != len(positions):
            problem = f'names ({len(names)}) and positions ({len(positions)}) differ in length'
        elif len(set(names)) != len(names):
            problem = f'a joint is named twice: {", ".join(sorted(n for n in set(names) if names.count(n) > 1))}'
        done = threading.Event()
        with self._lock:
            if problem is None and self._done is not None:
                problem = 'another motion is in progress'
            if problem is None:
                try:
                    self._sim.begin_move(dict(zip(names, positions, strict=True)),
                                         max_velocity=request.max_velocity or None)
                    self._done = done
                except SimulationError as exc:
                    problem = str(exc)
            config = self._sim.configuration()
        if problem is not None:
            self.get_logger().warning(f'MoveJoints goal aborted: {problem}')
            goal.abort()
            return MoveJoints.Result(reached=False, achieved=[config.get(n, math.nan) for n in names],
                                     message=problem)
        cancelled = False
        try:
            if not self._sim.moving:
                done.set()
            while not done.wait(self._feedback_period):
                if goal.is_cancel_requested:
                    with self._lock:
                        self._sim.cancel_move('cancelled by the client')
                    cancelled = True
                    break
                with self._lock:
                    config = self._sim.configuration()
                goal.publish_feedback(MoveJoints.Feedback(current=[config[n] for n in names]))
            with self._lock:
                result = self._sim.result
        finally:
            with self._lock:
                self._done = None
        reached = result is not None and result.reached
        achieved = result.configuration if result is not None else {}
        message = result.message if result is not None else 'no result'
        if cancelled:
            goal.canceled()
        elif reached:
            goal.succeed()
        else:
            goal.abort()
        self.get_logger().info(f'MoveJoints {dict(zip(names, positions, strict=True))}: '
                               f'{"reached" if reached else "not reached"} {message}'.rstrip())
        return MoveJoints.Result(reached=reached, achieved=[achieved[n] for n in names], message=message)

    # ------------------------------------------------------------------ ground truth

    def _on_query(self, request: QueryLockingState.Request,
                  response: QueryLockingState.Response) -> QueryLockingState.Response:
        """Whether the joint is locked at the current configuration, with that configuration."""
        with self._lock:
            config = self._sim.configuration()
            try:
                response.locked = self._sim.locked(request.joint)
                response.success = True
            except SimulationError as exc:
                response.success, response.message = False, str(exc)
        response.names = list(config)
        response.positions = list(config.values())
        return response

    def destroy_node(self) -> None:
        """Close the physics clients too, under the lock: a callback still running must not step a closed world."""
        if hasattr(self, '_sim'):
            with self._lock:
                self._closed = True
                self._sim.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Run the node; a bad world file or parameter value is logged and the process exits with status 1."""
    rclpy.init(args=args)
    node: FakePr2 | None = None
    executor = MultiThreadedExecutor(num_threads=4)
    failed = False
    try:
        node = FakePr2()
        rclpy.spin(node, executor=executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (JointdepError, InvalidParameterValueException) as exc:
        rclpy.logging.get_logger('fake_pr2').error(str(exc))
        failed = True
    finally:
        executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    if failed:
        sys.exit(1)
