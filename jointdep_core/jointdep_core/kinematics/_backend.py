"""Pinocchio, imported on first use with an error that says how to install it."""

from __future__ import annotations

from types import ModuleType
from typing import Any

from jointdep_core.kinematics.errors import KinematicsError

__all__ = ['pinocchio', 'se3']


def pinocchio() -> ModuleType:
    """The `pinocchio` module (PyPI: `pip install pin`; ROS: `apt install ros-jazzy-pinocchio`)."""
    try:
        import pinocchio as pin
    except ImportError as exc:
        raise KinematicsError(f'the kinematics need Pinocchio: pip install pin (or apt install '
                              f'ros-jazzy-pinocchio): {exc}') from exc
    return pin


def se3(rotation: Any, translation: Any) -> Any:
    """A pinocchio SE3 from a 3x3 rotation and a translation."""
    import numpy as np
    return pinocchio().SE3(np.asarray(rotation, dtype=np.float64), np.asarray(translation, dtype=np.float64))
