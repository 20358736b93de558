"""The PR2's robot description from the installed example-robot-data package, never from a copied file.

Lookup, first hit wins: the ament index (`example-robot-data` on a ROS install: apt
`ros-jazzy-example-robot-data`, or rosdep key `example-robot-data`), then the Python distribution
`example-robot-data` (pip, pinned in requirements.txt; its files live under `cmeel.prefix/share`).
`robot_description()` is the URDF text as robot_state_publisher would publish it (package:// URIs
kept); `resolve_packages` turns those URIs into file paths for pybullet.
"""

from __future__ import annotations

from functools import cache
from importlib import metadata
from pathlib import Path

from jointdep_sim.errors import SimulationError

__all__ = ['PACKAGE', 'URDF', 'find_share', 'pr2_urdf_path', 'resolve_packages', 'robot_description']

PACKAGE = 'example-robot-data'
URDF = 'robots/pr2_description/urdf/pr2.urdf'


def _from_ament() -> Path | None:
    """The package's share directory from the ament index, if it is registered there."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    except ImportError:
        return None
    try:
        share = Path(get_package_share_directory(PACKAGE))
    except (PackageNotFoundError, ValueError, OSError):      # OSError: no AMENT_PREFIX_PATH at all
        return None
    return share if (share / URDF).is_file() else None


def _from_distribution() -> Path | None:
    """The package's share directory from the installed Python distribution's file list."""
    try:
        distribution = metadata.distribution(PACKAGE)
    except metadata.PackageNotFoundError:
        return None
    for entry in distribution.files or ():
        if entry.as_posix().endswith(f'/{PACKAGE}/{URDF}'):
            path = Path(str(distribution.locate_file(entry)))
            if path.is_file():
                return path.parents[len(Path(URDF).parts) - 1]
    return None


@cache
def find_share() -> Path:
    """The share directory of example-robot-data; SimulationError saying how to install it when absent."""
    share = _from_ament() or _from_distribution()
    if share is None:
        raise SimulationError(f'robot pr2: the {PACKAGE} package is not installed (pip install -r '
                              f'requirements.txt, or apt install ros-jazzy-example-robot-data)')
    return share


def pr2_urdf_path() -> Path:
    """Path of the installed pr2.urdf."""
    return find_share() / URDF


def robot_description() -> str:
    """The PR2's URDF text, package:// URIs as shipped."""
    return pr2_urdf_path().read_text(encoding='utf-8')


def resolve_packages(text: str) -> str:
    """URDF text with `package://example-robot-data/` URIs turned into absolute file paths."""
    return text.replace(f'package://{PACKAGE}/', f'{find_share().as_posix()}/')
