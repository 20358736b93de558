"""The package layers: every import a package makes is declared in its package.xml, and the graph is acyclic."""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ('jointdep_core', 'jointdep_node', 'jointdep_sim', 'jointdep_ros')
# python3-* rosdep keys -> the modules they provide (pybullet's wheel ships pybullet_data; backports.zstd is the
# zstd binding rosbags itself installs, pinned in requirements.txt)
PYTHON_KEYS = {'python3-numpy': {'numpy'}, 'python3-scipy': {'scipy'}, 'python3-yaml': {'yaml'},
               'python3-pybullet': {'pybullet', 'pybullet_data'}, 'python3-rosbags': {'rosbags', 'backports'},
               'python3-matplotlib': {'matplotlib'}, 'python3-lz4': {'lz4'}, 'python3-apsw': {'apsw'}}


def _declared(package: str) -> set[str]:
    root = ElementTree.parse(REPO / package / 'package.xml').getroot()
    names = {element.text.strip() for tag in ('depend', 'exec_depend') for element in root.iter(tag)
             if element.text}
    return {module for name in names for module in PYTHON_KEYS.get(name, {name})}


def _imports(package: str) -> dict[str, set[str]]:
    """Top-level module -> the files of `package` that import it."""
    found: dict[str, set[str]] = {}
    for path in (REPO / package / package).rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
            names = ([alias.name for alias in node.names] if isinstance(node, ast.Import)
                     else [node.module] if isinstance(node, ast.ImportFrom) and node.module and not node.level
                     else [])
            for name in names:
                found.setdefault(name.split('.')[0], set()).add(str(path.relative_to(REPO)))
    return found


@pytest.mark.parametrize('package', PACKAGES)
def test_every_import_of_a_package_is_declared_in_its_package_xml(package: str) -> None:
    declared = _declared(package) | {package}
    missing = {module: files for module, files in _imports(package).items()
               if module not in declared and module not in sys.stdlib_module_names}
    assert not missing, f'{package}/package.xml lacks exec_depend on {missing}'


def test_the_package_dependency_graph_is_acyclic_and_the_core_has_no_ros() -> None:
    ours = {package: _declared(package) & set(PACKAGES) for package in PACKAGES}
    assert ours['jointdep_core'] == set()
    assert not {'rclpy', 'pybullet'} & set(_imports('jointdep_core'))
    order: list[str] = []
    while len(order) < len(PACKAGES):
        ready = [p for p in PACKAGES if p not in order and ours[p] <= set(order)]
        assert ready, f'a cycle among {set(PACKAGES) - set(order)}: {ours}'
        order += ready


def test_no_library_module_imports_the_command_line() -> None:
    for package in PACKAGES:
        for module, files in _imports(package).items():
            if module == 'jointdep_ros':
                offenders = [f for f in files if '/cli/' not in f]
                for path in offenders:
                    text = (REPO / path).read_text(encoding='utf-8')
                    assert 'jointdep_ros.cli' not in text, path
