"""jointdep_core imports, every module of it, in a clean process where ROS cannot be imported."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

CORE = Path(__file__).resolve().parents[2] / 'jointdep_core'

PROGRAM = r'''
import importlib, importlib.abc, pkgutil, sys

BLOCKED = ('rclpy', 'rosidl', 'ament_index_python', 'rosbags', 'pybullet', 'jointdep_msgs',
           'std_msgs', 'sensor_msgs', 'geometry_msgs', 'builtin_interfaces')

class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in BLOCKED or name.endswith('_msgs'):
            raise ImportError(f'ROS module {name} imported by jointdep_core')
        return None

sys.meta_path.insert(0, Block())
sys.path = [p for p in sys.path if 'install' not in p and '/opt/ros' not in p]
import jointdep_core
names = [m.name for m in pkgutil.walk_packages(jointdep_core.__path__, 'jointdep_core.')]
for name in names:
    importlib.import_module(name)
print(len(names) + 1, jointdep_core.__file__)
'''


def test_core_imports_without_ros_in_a_clean_environment() -> None:
    env = {'PATH': '/usr/bin:/bin', 'PYTHONPATH': str(CORE), 'HOME': '/tmp'}
    done = subprocess.run([sys.executable, '-c', PROGRAM], capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    count, path = done.stdout.split()
    assert int(count) >= 2
    assert Path(path).resolve().is_relative_to(CORE.resolve())
