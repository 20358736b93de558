"""The config YAMLs and the launch file name only executables and parameters that exist, with valid values."""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import pytest
import yaml
from rcl_interfaces.srv import GetParameters
from rclpy.parameter import parameter_value_to_python

from jointdep_node.processes import find_executable

REPO = Path(__file__).resolve().parents[2]
CONFIG = REPO / 'jointdep_ros' / 'config'
LAUNCH = REPO / 'jointdep_ros' / 'launch' / 'jointdep.launch.py'
NODES = {'belief_node': 'jointdep_ros.belief_node', 'maxce_node': 'jointdep_ros.maxce_node',
         'oracle_node': 'jointdep_ros.oracle_node', 'human_mover': 'jointdep_ros.human_mover',
         'cpd_node': 'jointdep_ros.cpd_node'}


def _specs(node: str):
    return importlib.import_module(NODES[node]).PARAMETERS


def _sim_parameters():
    return importlib.import_module('jointdep_sim.fake_pr2').PARAMETERS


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


def _launch_nodes() -> list[ast.Call]:
    tree = ast.parse(LAUNCH.read_text())
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, 'id', None) == 'Node']


def _keyword(call: ast.Call, name: str) -> ast.expr | None:
    return next((k.value for k in call.keywords if k.arg == name), None)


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
                declared = set(_specs(executable) if executable in NODES else _sim_parameters())
                assert names <= declared | {'use_sim_time'}, names - declared
            else:
                files = [c.value for c in ast.walk(entry) if isinstance(c, ast.Constant)
                         and isinstance(c.value, str) and c.value.endswith('.yaml')]
                folder = CONFIG if executable in NODES else REPO / 'jointdep_sim' / 'config'
                assert files == [f'{executable}.yaml'] and (folder / files[0]).is_file()


def test_a_node_started_with_its_config_file_takes_its_values(processes, ros_probe, tmp_path) -> None:
    values = yaml.safe_load((CONFIG / 'maxce_node.yaml').read_text())['maxce_node']['ros__parameters']
    processes.start([str(find_executable('jointdep_ros', 'maxce_node')), '--ros-args',
                     '--params-file', str(CONFIG / 'maxce_node.yaml'), '-p', 'seed:=7', '-p', 'server_wait:=60.0'],
                    name='maxce_node')
    client = ros_probe.node.create_client(GetParameters, '/maxce_node/get_parameters')
    assert client.wait_for_service(timeout_sec=30.0)
    names = sorted(values)
    answer = ros_probe.wait_future(client.call_async(GetParameters.Request(names=names)), 10.0)
    got = {name: parameter_value_to_python(value) for name, value in zip(names, answer.values)}
    assert got == {**values, 'seed': 7}
