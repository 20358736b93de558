"""Message types of bag topics: the rclpy class for raw publish/subscribe and the definition a bag embeds.

Definitions come from rosbags' bundled Jazzy store for the standard interfaces and, for any other
package (jointdep_msgs above all), from the `.msg` files it installs to `share/<pkg>/msg/`, found
through the ament index, so bags carry what the recording machine actually had.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.base import Nodetype, TypesysError

from .errors import BagError

__all__ = ['TypeResolver', 'split_type']


def split_type(msgtype: str) -> tuple[str, str, str]:
    """`pkg/msg/Name` as (pkg, 'msg', Name); also accepts the short `pkg/Name`."""
    parts = msgtype.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or not all(parts):
        raise BagError(f"message type {msgtype!r}: expected 'package/msg/Name'")
    return parts[0], parts[1], parts[2]


def _references(fields: list[tuple[str, Any]]) -> Iterator[str]:
    """Names of the message types the fields of a parsed definition refer to."""
    for _, (nodetype, payload) in fields:
        while nodetype in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            (nodetype, payload), _ = payload
        if nodetype == Nodetype.NAME:
            yield str(payload)


class TypeResolver:
    """Looks up message classes and bag definitions by type name; caches what it has found."""

    def __init__(self) -> None:
        self._store = get_typestore(Stores.ROS2_JAZZY)
        self._classes: dict[str, type[Any]] = {}

    def message_class(self, msgtype: str) -> type[Any]:
        """The installed Python message class (what rclpy needs to create raw publishers/subscriptions)."""
        if msgtype not in self._classes:
            package, kind, name = split_type(msgtype)
            try:
                self._classes[msgtype] = getattr(importlib.import_module(f'{package}.{kind}'), name)
            except (ImportError, AttributeError) as exc:
                raise BagError(f'message type {msgtype!r} is not installed here ({exc})') from exc
        return self._classes[msgtype]

    def definition(self, msgtype: str) -> tuple[str, str]:
        """The `ros2msg` definition (with its dependencies appended) and the RIHS01 hash of a type."""
        self._register(msgtype)
        try:
            text, _ = self._store.generate_msgdef(msgtype, ros_version=2)
            return text, self._store.hash_rihs01(msgtype)
        except TypesysError as exc:
            raise BagError(f'message type {msgtype!r}: {exc}') from exc

    def _register(self, msgtype: str) -> None:
        if msgtype in self._store.fielddefs:
            return
        package, kind, name = split_type(msgtype)
        try:
            path = Path(get_package_share_directory(package)) / kind / f'{name}.msg'
            text = path.read_text(encoding='utf-8')
        except (PackageNotFoundError, OSError) as exc:
            raise BagError(f'message type {msgtype!r}: no installed definition ({exc})') from exc
        try:
            types = get_types_from_msg(text, f'{package}/{kind}/{name}')
        except TypesysError as exc:
            raise BagError(f'{path}: cannot parse the definition of {msgtype!r}: {exc}') from exc
        for _, fields in types.values():
            for reference in _references(fields):
                self._register(reference)
        self._store.register(types)
