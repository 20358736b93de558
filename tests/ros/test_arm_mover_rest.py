"""arm_mover plans a motion from a felt state of the arm at rest, not from one that proprioception sent before.

The felt furniture states come from proprioception_node, later than the robot joint states they were
computed from. A goal sent right after a cancelled key turn used to be planned from a felt key of a
robot state taken while the arm still turned: the motion then ended short of or beyond its goal by as
much as the key had turned since (a run stopped at 1.397 rad for 1.45). Here the test plays the PR2
and proprioception: the arm rests, the only felt states are of robot states from before it came to
rest (the key at 0.3 rad), and a goal for the key is sent; the plan must wait for a felt state of the
arm at rest (the key at 0) and turn the wrist roll by the whole 1 rad. A goal cancelled while it
waits for that ends CANCELLED without moving (it used to start once a fresh felt state came, and the
goal after it was refused busy).
"""

from __future__ import annotations

from typing import Any

from rclpy.action import ActionClient
from trajectory_msgs.msg import JointTrajectory

from bad_messages import TIMEOUT, LogWatch, state_msg
from jointdep_msgs.action import MoveJoints
from jointdep_node.processes import find_executable
from pr2_robot import POSTURE, URDF, Robot
from std_msgs.msg import String
from waits import publish_until

ARM_MOVER = str(find_executable('jointdep_ros', 'arm_mover'))
ROLL = 'r_wrist_roll_joint'
STALE_STEPS = 50        # robot states (0.5 s of robot time) with only stale felt ones after the goal is accepted


def test_a_goal_is_planned_from_a_felt_state_of_the_arm_at_rest(processes, ros_probe) -> None:
    # rest_wait: the test's robot time must not run out before the fresh felt state comes
    proc = processes.start([ARM_MOVER, '--ros-args', '-p', 'rest_wait:=1000.0'], name='arm_mover')
    log = LogWatch(processes, proc, ros_probe)
    robot = Robot(ros_probe)
    trajectories: list[JointTrajectory] = []
    subscription = ros_probe.node.create_subscription(JointTrajectory, '/r_arm_controller/joint_trajectory',
                                                      trajectories.append, 10)
    client = ActionClient(ros_probe.node, MoveJoints, '/arm_mover/move_joints')
    robot.description.publish(String(data=URDF))
    stale = [99.0]                          # felt states of robot states from before the arm came to rest

    def resting_with_stale_felt() -> None:
        robot.step()
        stale[0] += 1e-3
        robot.felt.publish(state_msg(['drawer', 'key'], [0.0, 0.3], t=stale[0]))

    publish_until(ros_probe, resting_with_stale_felt, lambda: 'ready: ' in log.text())
    assert ros_probe.spin_until(lambda: subscription.get_publisher_count(), TIMEOUT), log.text()
    assert client.wait_for_server(timeout_sec=TIMEOUT), log.text()
    ros_probe.goal_responses_reach(client, TIMEOUT)  # an empty goal moves nothing

    def accepted(goal: MoveJoints.Goal) -> Any:
        sent = client.send_goal_async(goal)
        publish_until(ros_probe, resting_with_stale_felt, sent.done)
        assert sent.result().accepted
        for _ in range(STALE_STEPS):        # the goal is carried out meanwhile; no plan may come of these
            resting_with_stale_felt()
            if ros_probe.spin_until(lambda: trajectories, 0.02):
                break
        assert trajectories == [], 'planned from a felt state of the arm before it came to rest'
        return sent.result()

    # cancelled while it waits for rest: it ends CANCELLED and never moves (it used to start once rest came)
    waiting = accepted(MoveJoints.Goal(names=['key'], positions=[1.0]))
    ros_probe.wait_future(waiting.cancel_goal_async(), TIMEOUT)
    result = waiting.get_result_async()
    publish_until(ros_probe, resting_with_stale_felt, result.done)
    assert result.result().result.outcome == MoveJoints.Result.CANCELLED, result.result().result.message

    def resting_with_fresh_felt() -> None:
        robot.step()
        robot.felt.publish(state_msg(['drawer', 'key'], [0.0, 0.0], t=robot.t - 0.01))

    accepted(MoveJoints.Goal(names=['key'], positions=[1.0]))
    publish_until(ros_probe, resting_with_fresh_felt, lambda: trajectories)
    assert len(trajectories) == 1, 'the cancelled goal moved the arm too'
    trajectory = trajectories[0]
    roll = trajectory.joint_names.index(ROLL)
    turned = trajectory.points[-1].positions[roll] - POSTURE[ROLL]
    assert abs(abs(turned) - 1.0) < 1e-3, turned      # from the stale felt key it was 0.7
    assert proc.poll() is None
