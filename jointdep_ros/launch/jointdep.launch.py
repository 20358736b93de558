"""The jointdep node graph for a full ROS 2 install: `ros2 launch jointdep_ros jointdep.launch.py world:=...`.

With `sim:=true` (default) the fake PR2 moves the furniture, at `rate:=` times real time, and every
node runs on its /clock (use_sim_time); with `sim:=false` the robot's own joint_states and
ft/r_gripper_motor are used and `human_mover` asks the person to move the joints. Every name is
relative: `ros2 launch ... --ros-args -r __ns:=/cabinet1` (or a PushRosNamespace around this file)
moves the whole graph.
`oracle:=human` asks the locking state at the terminal of oracle_node: give it one with
`terminal:='xterm -e'` (ros2 launch does not pass its stdin to nodes); human_mover gets one the same way.
`robot:=pr2` talks to a whole PR2 holding the furniture (fake_pr2's `robot: pr2` with `sim:=true`, a
real PR2-like robot with `sim:=false`): proprioception_node and arm_mover join the graph and the
other nodes read furniture/joint_states and move through arm_mover/move_joints. The nodes and these
wiring parameters per robot come from one table, jointdep_ros.robots (as `jointdep explore --robot`);
they override the config files' values of the same names.
Every launch explores anew: belief_node logs to a new `$ROS_HOME/jointdep/observations-<time>.jsonl`
(ROS_HOME defaults to ~/.ros); `resume:=true` continues `log:=` (default: the newest of those logs),
and belief_node refuses a log written for another world. `jointdep reset` starts a running graph over.
"""

import os
from pathlib import Path

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, SetEnvironmentVariable
from launch.conditions import IfCondition
from launch.launch_context import LaunchContext
from launch.substitution import Substitution
from launch.substitutions import EnvironmentVariable, LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch.utilities import perform_substitutions
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare

from jointdep_core.run_logs import choose_log
from jointdep_node.processes import RESTARTABLE_TRANSPORTS, TRANSPORTS
from jointdep_ros.robots import ROBOT_NODES, Robot, wiring, wiring_choices

RESPAWN_DELAY = 1.0   # [s] before a node that died is started again (respawn:=true)
LOG_FOLDER = Path(os.environ.get('ROS_HOME', '~/.ros')).expanduser() / 'jointdep'   # where new logs go


class _ChosenLog(Substitution):
    """The observation log of this launch (jointdep_core.run_logs.choose_log, as `jointdep explore` picks its own).

    Chosen once per launch and kept, so a respawned belief_node reopens the same log.
    """

    def __init__(self, log: LaunchConfiguration, resume: LaunchConfiguration) -> None:
        super().__init__()
        self._log, self._resume = log, resume
        self._chosen: str | None = None

    def describe(self) -> str:
        """How the launch log lists this substitution."""
        return 'the observation log (log:=, resume:=)'

    def perform(self, context: LaunchContext) -> str:
        """A new log, or with resume:=true the one to continue; ObservationLogError explains a bad choice."""
        if self._chosen is None:
            given = perform_substitutions(context, [self._log]).strip()
            resume = perform_substitutions(context, [self._resume]).strip().lower() in ('true', '1', 'yes')
            self._chosen = str(choose_log(Path(given).expanduser() if given else None, resume=resume,
                                          folder=LOG_FOLDER, log_option='log:=', resume_option='resume:=true'))
        return self._chosen


def _text(value: Substitution) -> ParameterValue:
    """A string parameter from a substitution, kept as text: launch_ros reads a substitution's result as YAML, so a
    world file named `on` would arrive as a boolean. (Digits with an `e`, such as 907258334e52, still reach rcl
    as a double through launch's parameter file, ros2/ros2cli#862: `jointdep explore` makes ids that start `x`.)"""
    return ParameterValue(value, value_type=str)


def _wired(executable: str, robot: LaunchConfiguration) -> dict[str, ParameterValue]:
    """The parameters that wire `executable` to the robot chosen by `robot:=` (jointdep_ros.robots.WIRING)."""
    return {name: _text(PythonExpression([repr(choices), "['", robot, "']"]))
            for name, choices in wiring_choices(executable).items()}


def _robot_needs(executable: str, robot: LaunchConfiguration) -> IfCondition:
    """True when the robot chosen by `robot:=` needs `executable` (jointdep_ros.robots.ROBOT_NODES)."""
    robots = [str(r) for r, nodes in ROBOT_NODES.items() if executable in nodes]
    return IfCondition(PythonExpression(["'", robot, f"' in {robots!r}"]))


def generate_launch_description() -> LaunchDescription:
    """fake_pr2 or human_mover (robot pr2: proprioception_node, arm_mover), cpd/belief/oracle/maxce_node."""
    config = PathJoinSubstitution([FindPackageShare('jointdep_ros'), 'config'])
    world = _text(LaunchConfiguration('world'))
    sim = LaunchConfiguration('sim')
    robot = LaunchConfiguration('robot')
    use_changepoints = LaunchConfiguration('use_changepoints')
    terminal = LaunchConfiguration('terminal')
    respawn = PythonExpression(["'", LaunchConfiguration('respawn'), "'.lower() in ('true', '1', 'yes')"])
    restart = {'respawn': respawn, 'respawn_delay': RESPAWN_DELAY}
    arm_action = wiring(Robot.PR2, 'maxce_node')['move_action']
    move_action = PythonExpression([f"{arm_action!r} if '", robot, "' == 'pr2' else "
                                    "('fake_pr2/move_joints' if '", sim, "' == 'true' else 'human_mover/move_joints')"])
    log = _text(_ChosenLog(LaunchConfiguration('log'), LaunchConfiguration('resume')))
    human_mover = IfCondition(PythonExpression(["'", sim, "' != 'true' and '", robot, "' == 'gripper'"]))
    return LaunchDescription([
        DeclareLaunchArgument('world', default_value='pr2_cabinet', description='built-in world or world file'),
        DeclareLaunchArgument('strategy', default_value='maxce', description='maxce | entropy | random'),
        DeclareLaunchArgument('actions', default_value='30', description='exploration steps'),
        DeclareLaunchArgument('seed', default_value='0', description='strategy seed'),
        DeclareLaunchArgument('oracle', default_value='sim', description='sim | human'),
        DeclareLaunchArgument('sim', default_value='true', description='true: fake PR2; false: a real robot'),
        DeclareLaunchArgument('robot', default_value=str(Robot.GRIPPER), choices=[str(r) for r in Robot],
                              description='gripper: furniture joints on joint_states; pr2: the whole PR2 holds the '
                                          'furniture (proprioception_node, arm_mover)'),
        DeclareLaunchArgument('use_changepoints', default_value='true', description='learn segments from F/T'),
        DeclareLaunchArgument('log', default_value='',
                              description='observation log (default: a new observations-<time>.jsonl in '
                                          '$ROS_HOME/jointdep); one that holds observations only with resume:=true'),
        DeclareLaunchArgument('resume', default_value='false',
                              description='true: continue log:= (default: the newest log in $ROS_HOME/jointdep) '
                                          'after its last step; a log of another world is refused'),
        DeclareLaunchArgument('terminal', default_value='', description="prefix giving a terminal, e.g. 'xterm -e'"),
        DeclareLaunchArgument('rate', default_value='1.0', description='fake PR2: simulated seconds per wall second'),
        DeclareLaunchArgument('respawn', default_value='false',
                              description='restart a node that dies (after 1 s); maxce_node continues '
                                          "from belief_node's state, belief_node from its log, cpd_node from its "
                                          'motion journal, fake_pr2 from its state_file'),
        DeclareLaunchArgument('exploration', default_value='', description='exploration id (belief_node takes only '
                                                                           'its observations)'),
        SetEnvironmentVariable(TRANSPORTS, EnvironmentVariable(TRANSPORTS, default_value=RESTARTABLE_TRANSPORTS),
                               condition=IfCondition(respawn)),   # as jointdep explore --respawn: processes.restartable
        Node(**restart, package='jointdep_sim', executable='fake_pr2', condition=IfCondition(sim),
             parameters=[PathJoinSubstitution([FindPackageShare('jointdep_sim'), 'config', 'fake_pr2.yaml']),
                         {'world': world, 'rate': LaunchConfiguration('rate')}, _wired('fake_pr2', robot)]),
        Node(**restart, package='jointdep_ros', executable='human_mover', condition=human_mover,
             parameters=[PathJoinSubstitution([config, 'human_mover.yaml'])], prefix=terminal),
        Node(**restart, package='jointdep_ros', executable='proprioception_node',
             condition=_robot_needs('proprioception_node', robot),
             parameters=[PathJoinSubstitution([config, 'proprioception_node.yaml']), {'world': world}]),
        Node(**restart, package='jointdep_ros', executable='arm_mover', condition=_robot_needs('arm_mover', robot),
             parameters=[PathJoinSubstitution([config, 'arm_mover.yaml']), {'world': world}]),
        Node(**restart, package='jointdep_ros', executable='cpd_node', condition=IfCondition(use_changepoints),
             parameters=[PathJoinSubstitution([config, 'cpd_node.yaml']), {'world': world},
                         _wired('cpd_node', robot), {'use_sim_time': sim}]),
        Node(**restart, package='jointdep_ros', executable='belief_node',
             parameters=[PathJoinSubstitution([config, 'belief_node.yaml']),
                         {'world': world, 'log': log,
                          'use_changepoints': use_changepoints,
                          'exploration': _text(LaunchConfiguration('exploration'))}, {'use_sim_time': sim}]),
        Node(**restart, package='jointdep_ros', executable='oracle_node', prefix=terminal,
             parameters=[PathJoinSubstitution([config, 'oracle_node.yaml']), _wired('oracle_node', robot),
                         {'backend': _text(LaunchConfiguration('oracle')), 'world': world}, {'use_sim_time': sim}]),
        Node(**restart, package='jointdep_ros', executable='maxce_node',
             parameters=[PathJoinSubstitution([config, 'maxce_node.yaml']), _wired('maxce_node', robot),
                         {'world': world, 'strategy': _text(LaunchConfiguration('strategy')),
                          'max_actions': LaunchConfiguration('actions'), 'seed': LaunchConfiguration('seed'),
                          'move_action': _text(move_action), 'source': _text(LaunchConfiguration('oracle')),
                          'exploration': _text(LaunchConfiguration('exploration'))}, {'use_sim_time': sim}]),
    ])
