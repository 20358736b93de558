"""arm_mover plans a motion from the robot state at rest and the part where that state puts it, never from a
felt state of an older robot state.

The felt furniture states come from proprioception_node, later than the robot joint states they were
computed from. A goal sent right after a cancelled key turn used to be planned from a felt key of a
robot state taken while the arm still turned: the motion then ended short of or beyond its goal by as
much as the key had turned since (a run stopped at 1.397 rad for 1.45). Here the test plays the PR2
and proprioception: the only felt states put the key at 0.3 rad, the robot's posture at 0. A goal
sent while the arm still moves waits for rest, and cancelled there it ends CANCELLED without moving
(it used to start once rest came, and the goal after it was refused busy). A goal sent with the arm
at rest turns the wrist roll by the whole 1 rad (from the stale felt key it was 0.7).
"""

from __future__ import annotations

from rclpy.action import ActionClient
from trajectory_msgs.msg import JointTrajectory

from bad_messages import TIMEOUT, LogWatch, state_msg
from jointdep_msgs.action import MoveJoints
from jointdep_node.processes import find_executable
from pr2_robot import POSTURE, URDF, Robot
from std_msgs.msg import String
from waits import publish_until, publish_until_ready

ARM_MOVER = str(find_executable('jointdep_ros', 'arm_mover'))
ROLL = 'r_wrist_roll_joint'
MOVING_STEPS = 50       # robot states (0.5 s of robot time) of the arm moving after the goal is accepted


def test_a_goal_is_planned_from_the_robot_state_at_rest_not_from_a_stale_felt_state(processes, ros_probe) -> None:
    # rest_wait: the test's robot time must not run out while the goal waits for rest
    proc = processes.start([ARM_MOVER, '--ros-args', '-p', 'rest_wait:=1000.0'], name='arm_mover')
    log = LogWatch(processes, proc, ros_probe)
    robot = Robot(ros_probe)
    trajectories: list[JointTrajectory] = []
    subscription = ros_probe.node.create_subscription(JointTrajectory, 'r_arm_controller/joint_trajectory',
                                                      trajectories.append, 10)
    client = ActionClient(ros_probe.node, MoveJoints, 'arm_mover/move_joints')
    robot.description.publish(String(data=URDF))
    stale = [99.0]                          # felt states of robot states long gone: the key at 0.3 rad

    def state(roll: float) -> None:
        robot.positions[ROLL] = roll
        robot.step()
        stale[0] += 1e-3
        robot.felt.publish(state_msg(['drawer', 'key'], [0.0, 0.3], t=stale[0]))

    def moving() -> None:                   # the wrist roll turns 1 mrad per state: never at rest, even in
        state(POSTURE[ROLL] + 1e-3 * len(robot.stamps))     # the states arm_mover takes after dropping some

    def resting() -> None:
        state(POSTURE[ROLL])

    publish_until_ready(ros_probe, resting, 'arm_mover')
    assert ros_probe.spin_until(lambda: subscription.get_publisher_count(), TIMEOUT), log.text()
    assert client.wait_for_server(timeout_sec=TIMEOUT), log.text()
    ros_probe.goal_responses_reach(client, TIMEOUT)  # an empty goal moves nothing

    # sent while the arm moves: it waits; cancelled there, it ends CANCELLED and never moves
    sent = client.send_goal_async(MoveJoints.Goal(names=['key'], positions=[1.0]))
    publish_until(ros_probe, moving, sent.done)
    waiting = sent.result()
    assert waiting.accepted
    for _ in range(MOVING_STEPS):           # the goal is carried out meanwhile; no plan may come of these
        moving()
        if ros_probe.spin_until(lambda: trajectories, 0.02):
            break
    assert trajectories == [], 'planned while the arm still moved'
    ros_probe.wait_future(waiting.cancel_goal_async(), TIMEOUT)
    result = waiting.get_result_async()
    publish_until(ros_probe, moving, result.done)
    assert result.result().result.outcome == MoveJoints.Result.CANCELLED, result.result().result.message

    # sent with the arm at rest: planned from the robot's posture (key 0), not from the felt key (0.3)
    sent = client.send_goal_async(MoveJoints.Goal(names=['key'], positions=[1.0]))
    publish_until(ros_probe, resting, lambda: trajectories and sent.done())   # two topics: either may come first
    assert sent.result().accepted
    assert len(trajectories) == 1, 'the cancelled goal moved the arm too'
    trajectory = trajectories[0]
    roll = trajectory.joint_names.index(ROLL)
    turned = trajectory.points[-1].positions[roll] - POSTURE[ROLL]
    assert abs(abs(turned) - 1.0) < 1e-3, turned      # from the stale felt key it was 0.7
    assert proc.poll() is None
