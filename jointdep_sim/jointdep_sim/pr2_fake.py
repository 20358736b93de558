"""fake_pr2 with `robot: pr2`: what the whole simulated PR2 publishes and takes, on the node fake_pr2 runs.

A PR2 publishes its own joints on joint_states (every movable joint of its URDF, 100 Hz), the wrist
wrench on ft/r_gripper_motor (1 kHz, frame r_wrist_roll_link, the hand's weight in it) and, through
robot_state_publisher, its URDF on robot_description (std_msgs/String, reliable, transient local);
it takes arm commands on r_arm_controller/joint_trajectory (trajectory_msgs/JointTrajectory, the
topic interface of ros2_control's joint trajectory controller; a joint whose tracking error exceeds
its `constraints.<joint>.trajectory` aborts the trajectory and the arm holds, with a warning). The
furniture's true configuration goes only to `ground_truth_topic`, for tests; nothing in the
exploration graph reads it.

fake_pr2 keeps its clock and rate: `Pr2Ticker` steps the Pr2World by joint-state periods as
ticks.Ticker does for the gripper, `Pr2Topics` adds the PR2's own topics to the node.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from jointdep_core.world_types import World
from jointdep_node.qos import JOINT_STATE_DEPTH
from jointdep_node.rejections import Rejection, RejectionKind, Rejections
from numpy.typing import NDArray
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory

from jointdep_sim.errors import SimulationError
from jointdep_sim.pr2_parameters import GROUND_TRUTH, PR2_TOPICS
from jointdep_sim.pr2_robot import ARM_JOINTS, PathAbort, Pr2World
from jointdep_sim.simulation import WrenchSamples

__all__ = ['JOINT_STATE_PERIOD', 'Pr2Fake', 'Pr2Ticker', 'Pr2Topics', 'Tick', 'description_qos']
JOINT_STATE_PERIOD = 0.01   # [s] joint_states at 100 Hz, as on the PR2


def description_qos() -> QoSProfile:
    """robot_description as robot_state_publisher offers it: reliable, transient local, the latest one."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


@dataclass(frozen=True, eq=False)
class Tick:
    """One joint-state period (as ticks.Tick): the robot's joint states at its end and the F/T samples of its steps."""

    t: float
    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    effort: NDArray[np.float64]
    wrench: WrenchSamples
    publish: bool = True       # a robot publishes its joint states every period, moving or not


class Pr2Ticker:
    """Steps a Pr2World by whole joint-state periods; each tick carries the robot's joint states and F/T samples."""

    def __init__(self, simulation: Pr2World, *, period: float = JOINT_STATE_PERIOD) -> None:
        steps = round(period / simulation.time_step)
        if steps < 1 or abs(steps * simulation.time_step - period) > 1e-9:
            raise SimulationError(f'joint state period {period} s is not a whole number of physics steps of '
                                  f'{simulation.time_step} s')
        self.simulation = simulation
        self.period = period
        self.steps = steps

    @property
    def names(self) -> tuple[str, ...]:
        """The joint names of every tick's states: the robot's movable joints."""
        return self.simulation.joint_names

    def tick(self) -> Tick:
        """Advance one period; the robot's joint states are those after its last step."""
        samples = self.simulation.step(self.steps)
        position, velocity, effort = self.simulation.joint_states()
        return Tick(float(samples.t[-1]), position, velocity, effort, samples)


class Pr2Topics:
    """The PR2's robot_description, arm trajectory input and the ground-truth output, on `node`.

    `stamp(header, sim_time)` stamps messages with the node's time for a simulated time.
    """

    def __init__(self, node: Node, simulation: Pr2World,
                 stamp: Callable[[Any, float], None], rejections: Rejections, *,
                 trajectory_topic: str = PR2_TOPICS['trajectory_topic'][0],
                 robot_description_topic: str = PR2_TOPICS['robot_description_topic'][0],
                 ground_truth_topic: str = GROUND_TRUTH) -> None:
        self.node = node
        self.simulation = simulation
        self.stamp = stamp
        self.rejections = rejections
        self._description = node.create_publisher(String, robot_description_topic, description_qos())
        self._description.publish(String(data=simulation.robot_description))
        self._truth = node.create_publisher(JointState, ground_truth_topic, JOINT_STATE_DEPTH)
        self._trajectories = node.create_subscription(JointTrajectory, trajectory_topic, self._on_trajectory, 10)

    def _on_trajectory(self, message: JointTrajectory) -> None:
        """Follow a new trajectory from now (as the joint trajectory controller does); empty: hold."""
        names = list(message.joint_names)
        times = [point.time_from_start.sec + 1e-9 * point.time_from_start.nanosec for point in message.points]
        positions = [list(point.positions) for point in message.points]
        rejection = None
        if any(len(row) != len(names) for row in positions):
            rejection = Rejection(RejectionKind.LENGTH_MISMATCH, f'every point needs {len(names)} positions')
        elif not all(math.isfinite(v) for row in positions for v in row):
            rejection = Rejection(RejectionKind.NON_FINITE, 'points[].positions holds NaN or infinity')
        else:
            try:
                self.simulation.follow(names, times, positions)
            except SimulationError as exc:
                rejection = Rejection(RejectionKind.UNUSABLE, str(exc))
        if rejection is not None:
            self.rejections.reject(self._trajectories.topic_name, rejection)

    def publish_truth(self, sim_time: float) -> None:
        """The furniture's true configuration at `sim_time` (right after a tick)."""
        config = self.simulation.raw_configuration()
        state = JointState()
        self.stamp(state.header, sim_time)
        state.name = list(config)
        state.position = [float(v) for v in config.values()]
        self._truth.publish(state)


class Pr2Fake:
    """Everything fake_pr2 needs for `robot: pr2`: the simulation, its ticker and the PR2's topics on `node`."""

    def __init__(self, node: Node, world: World, values: dict[str, Any],
                 stamp: Callable[[Any, float], None], rejections: Rejections,
                 configuration: dict[str, float] | None = None) -> None:
        self.simulation = Pr2World(world, seed=int(values['seed']), force_noise=float(values['force_noise']),
                                   torque_noise=float(values['torque_noise']), force_bias=values['force_bias'],
                                   torque_bias=values['torque_bias'], configuration=configuration,
                                   path_tolerance={joint: float(values[f'constraints.{joint}.trajectory'])
                                                   for joint in ARM_JOINTS},
                                   on_abort=lambda abort: _log_abort(node, abort))
        self.ticker = Pr2Ticker(self.simulation)
        self.topics = Pr2Topics(node, self.simulation, stamp, rejections,
                                trajectory_topic=values['trajectory_topic'],
                                robot_description_topic=values['robot_description_topic'],
                                ground_truth_topic=values['ground_truth_topic'])

    @staticmethod
    def goal_problem() -> str:
        """Why fake_pr2 does not move furniture joints itself with the whole robot."""
        return 'robot pr2: furniture joints are moved by the arm: send MoveJoints to arm_mover'


def _log_abort(node: Node, abort: PathAbort) -> None:
    """Say which joint left its path, as the joint trajectory controller does when it aborts."""
    node.get_logger().warning(f'r_arm_controller: trajectory aborted at t={abort.t:.3f} s ({abort.into:.3f} s into '
                              f'it), holding: {abort.joint} '
                              f'{abort.error * 1e3:.2f} mrad off its path (tolerance {abort.tolerance * 1e3:.2f} mrad)')
