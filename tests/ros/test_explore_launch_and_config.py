"""The config YAMLs and the launch file name only executables and parameters that exist, with valid values."""

from __future__ import annotations

import ast
import importlib
import math
import re
from pathlib import Path

import pytest
import yaml
from rcl_interfaces.srv import GetParameters
from rclpy.parameter import parameter_value_to_python

from jointdep_node.processes import find_executable
from jointdep_ros.robots import ROBOT_NODES, WIRING, Robot, robot_nodes, wiring

REPO = Path(__file__).resolve().parents[2]
CONFIG = REPO / 'jointdep_ros' / 'config'
LAUNCH = REPO / 'jointdep_ros' / 'launch' / 'jointdep.launch.py'
NODES = {'belief_node': 'jointdep_ros.belief_node', 'maxce_node': 'jointdep_ros.maxce_node',
         'oracle_node': 'jointdep_ros.oracle_node', 'human_mover': 'jointdep_ros.human_mover',
         'cpd_node': 'jointdep_ros.cpd_node', 'proprioception_node': 'jointdep_ros.proprioception_node',
         'arm_mover': 'jointdep_ros.arm_mover'}


def _specs(node: str):
    return importlib.import_module(NODES[node]).PARAMETERS


def _sim_parameters():
    return importlib.import_module('jointdep_sim.fake_pr2').PARAMETERS


def _declared(executable: str):
    return _specs(executable) if executable in NODES else _sim_parameters()


def _console_scripts(package: str) -> set[str]:
    text = (REPO / package / 'setup.py').read_text()
    block = re.search(r"'console_scripts':\s*\[(.*?)\]", text, re.S)
    return set(re.findall(r"'([\w-]+)\s*=", block.group(1))) if block else set()


@pytest.mark.parametrize('node', sorted(NODES))
def test_config_file_sets_every_declared_parameter_to_a_valid_value(node: str) -> None:
    data = yaml.safe_load((CONFIG / f'{node}.yaml').read_text())
    assert list(data) == [node]
    values = data[node]['ros__parameters']
    specs = _specs(node)
    assert set(values) == set(specs), set(values) ^ set(specs)
    for name, value in values.items():
        spec = specs[name]
        assert type(value) is type(spec.default), (name, value, spec.default)
        assert spec.check is None or spec.check(value) is None, (name, value, spec.check(value))
        if isinstance(value, float):           # the file shows the defaults, floats perhaps rounded
            assert math.isclose(value, spec.default, rel_tol=1e-4), (name, value, spec.default)
        else:
            assert value == spec.default, (name, value, spec.default)


@pytest.mark.parametrize('robot', list(Robot))
def test_the_robot_table_wires_only_declared_parameters_with_valid_values(robot: Robot) -> None:
    assert set(WIRING) <= {'fake_pr2', *NODES} and set(ROBOT_NODES) == set(Robot)
    assert set(robot_nodes(robot)) <= set(NODES)
    for executable in WIRING:
        specs = _declared(executable)
        for name, value in wiring(robot, executable).items():
            spec = specs[name]
            assert type(value) is type(spec.default), (executable, name, value)
            assert spec.check is None or spec.check(value) is None, (executable, name, value, spec.check(value))
            if robot is Robot.GRIPPER:         # the gripper's wiring is every node's default
                assert value == spec.default, (executable, name, value, spec.default)


def test_the_robot_table_names_the_robots_fake_pr2_simulates() -> None:
    from jointdep_sim.pr2_parameters import GROUND_TRUTH, ROBOTS

    assert tuple(str(r) for r in Robot) == ROBOTS
    for robot in Robot:
        assert wiring(robot, 'fake_pr2') == {'robot': str(robot)}
        for executable in WIRING:          # nothing in the graph is pointed at the ground truth
            assert GROUND_TRUTH not in wiring(robot, executable).values()


def _launch_nodes() -> list[ast.Call]:
    tree = ast.parse(LAUNCH.read_text())
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, 'id', None) == 'Node']


def _keyword(call: ast.Call, name: str) -> ast.expr | None:
    return next((k.value for k in call.keywords if k.arg == name), None)


def _is_wiring(entry: ast.expr) -> bool:
    """`_wired('<executable>', robot)`: the robot table's parameters of a node (checked against the table)."""
    return isinstance(entry, ast.Call) and getattr(entry.func, 'id', None) == '_wired'


def test_launch_file_starts_every_node_once_with_executables_that_exist() -> None:
    started = []
    for call in _launch_nodes():
        package = ast.literal_eval(_keyword(call, 'package'))
        executable = ast.literal_eval(_keyword(call, 'executable'))
        assert executable in _console_scripts(package), (package, executable)
        assert find_executable(package, executable).is_file()
        started.append(executable)
    assert sorted(started) == sorted(['fake_pr2', *NODES])


def test_launch_file_names_only_config_files_and_parameters_that_exist() -> None:
    for call in _launch_nodes():
        executable = ast.literal_eval(_keyword(call, 'executable'))
        parameters = _keyword(call, 'parameters')
        assert isinstance(parameters, ast.List)
        for entry in parameters.elts:
            if isinstance(entry, ast.Dict):
                names = {ast.literal_eval(key) for key in entry.keys}
                declared = set(_declared(executable))
                assert names <= declared | {'use_sim_time'}, names - declared
            elif _is_wiring(entry):
                assert ast.literal_eval(entry.args[0]) == executable and executable in WIRING
            else:
                files = [c.value for c in ast.walk(entry) if isinstance(c, ast.Constant)
                         and isinstance(c.value, str) and c.value.endswith('.yaml')]
                folder = CONFIG if executable in NODES else REPO / 'jointdep_sim' / 'config'
                assert files == [f'{executable}.yaml'] and (folder / files[0]).is_file()


def _is_text(value: ast.expr, assigned: dict[str, ast.expr]) -> bool:
    """`_text(...)`, or a name assigned one: a substitution that reaches the node as a string, never YAML-typed."""
    if isinstance(value, ast.Name) and value.id in assigned:
        value = assigned[value.id]
    return isinstance(value, ast.Call) and getattr(value.func, 'id', None) == '_text'


def test_launch_file_passes_every_string_parameter_from_a_substitution_as_text() -> None:
    tree = ast.parse(LAUNCH.read_text())
    assigned = {n.targets[0].id: n.value for n in ast.walk(tree)
                if isinstance(n, ast.Assign) and isinstance(n.targets[0], ast.Name)}
    checked = 0
    for call in _launch_nodes():
        executable = ast.literal_eval(_keyword(call, 'executable'))
        declared = _declared(executable)
        for entry in _keyword(call, 'parameters').elts:
            if not isinstance(entry, ast.Dict):
                continue
            for key, value in zip(entry.keys, entry.values):
                name = ast.literal_eval(key)
                if name in declared and isinstance(declared[name].default, str) and not isinstance(value, ast.Constant):
                    assert _is_text(value, assigned), (executable, name)
                    checked += 1
    assert checked >= 10


def test_launch_file_wires_every_node_by_the_robot_table_and_starts_a_robot_s_nodes_only_for_it() -> None:
    wired, conditional = set(), set()
    for call in _launch_nodes():
        executable = ast.literal_eval(_keyword(call, 'executable'))
        if any(_is_wiring(entry) for entry in _keyword(call, 'parameters').elts):
            wired.add(executable)
        condition = _keyword(call, 'condition')
        if isinstance(condition, ast.Call) and getattr(condition.func, 'id', None) == '_robot_needs':
            assert ast.literal_eval(condition.args[0]) == executable
            conditional.add(executable)
    assert wired == set(WIRING)
    assert conditional == {node for robot in Robot for node in robot_nodes(robot)}


def test_a_node_started_with_its_config_file_takes_its_values(processes, ros_probe, tmp_path) -> None:
    values = yaml.safe_load((CONFIG / 'maxce_node.yaml').read_text())['maxce_node']['ros__parameters']
    processes.start([str(find_executable('jointdep_ros', 'maxce_node')), '--ros-args',
                     '--params-file', str(CONFIG / 'maxce_node.yaml'), '-p', 'seed:=7', '-p', 'server_wait:=60.0'],
                    name='maxce_node')
    client = ros_probe.node.create_client(GetParameters, 'maxce_node/get_parameters')
    assert client.wait_for_service(timeout_sec=30.0)
    names = sorted(values)
    answer = ros_probe.call(client, GetParameters.Request(names=names), 30.0)
    got = {name: parameter_value_to_python(value) for name, value in zip(names, answer.values)}
    assert got == {**values, 'seed': 7}
