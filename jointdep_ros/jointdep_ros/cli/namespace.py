"""The ROS namespace a command works in: --namespace, else ROS_NAMESPACE, else the root; checked before any node.

A name rclpy would refuse (`bad ns!`) is an argparse error naming the value and what is wrong with
it, not a traceback from deep inside node creation.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable

__all__ = ['ENVIRONMENT', 'add_namespace_argument', 'ros_namespace']

ENVIRONMENT = 'ROS_NAMESPACE'


def ros_namespace(text: str) -> str:
    """`text` as an absolute namespace (`cabinet` -> `/cabinet`; '' and '/' are the root, ''); ValueError if invalid."""
    from rclpy.exceptions import InvalidNamespaceException
    from rclpy.validate_namespace import validate_namespace

    if text in ('', '/'):
        return ''
    absolute = text if text.startswith('/') else f'/{text}'
    try:
        validate_namespace(absolute)
    except InvalidNamespaceException as exc:
        reason = str(exc).splitlines()[0].removeprefix('Invalid namespace: ').rstrip(':')
        raise ValueError(f'{text!r} is not a ROS namespace: {reason}') from None
    return absolute


def _checked(environment: str | None) -> Callable[[str], str]:
    """The argparse type of --namespace; its message says when the value came from ROS_NAMESPACE."""
    def check(text: str) -> str:
        try:
            return ros_namespace(text)
        except ValueError as exc:
            source = f' (from {ENVIRONMENT})' if environment is not None and text == environment else ''
            raise argparse.ArgumentTypeError(f'{exc}{source}') from None
    return check


def add_namespace_argument(parser: argparse.ArgumentParser, what: str, *, from_environment: bool = True) -> None:
    """Add `--namespace NS` (`what` it is the namespace of), checked as it is parsed; its default is
    ROS_NAMESPACE, or with `from_environment=False` the root namespace."""
    if not from_environment:
        parser.add_argument('--namespace', type=_checked(None), default='', metavar='NS',
                            help=f'ROS namespace of {what}, e.g. /cabinet1 (default: the root namespace; '
                                 f'${ENVIRONMENT} is not read)')
        return
    environment = os.environ.get(ENVIRONMENT)
    parser.add_argument('--namespace', type=_checked(environment), default=environment or '', metavar='NS',
                        help=f'ROS namespace of {what}, e.g. /cabinet1 (default: ${ENVIRONMENT}, else the root '
                             'namespace)')
