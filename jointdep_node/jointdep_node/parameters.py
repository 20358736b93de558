"""Declared-and-validated node parameters: every parameter has a default and a check run on every set."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

__all__ = ['Check', 'Spec', 'at_least', 'declare_all', 'finite', 'integer_at_least', 'non_empty', 'one_of', 'positive',
           'topic_name']

# A check returns None when the value is acceptable, else the problem in a few words.
Check = Callable[[Any], 'str | None']


@dataclass(frozen=True)
class Spec:
    """One parameter: its default, what it means, its check, and whether it may change while running."""

    default: Any
    description: str
    check: Check | None = None
    read_only: bool = False


def declare_all(node: Node, specs: dict[str, Spec]) -> dict[str, Any]:
    """Register the checks as an on-set-parameters callback, declare every spec, return the values.

    A bad value given at start-up raises rclpy's InvalidParameterValueException naming the parameter;
    a bad value set later is refused with the same reason and the old value stays.
    """
    def validate(params: Sequence[Parameter]) -> SetParametersResult:
        for param in params:
            spec = specs.get(param.name)
            if spec is None or spec.check is None:
                continue
            problem = spec.check(param.value)
            if problem is not None:
                return SetParametersResult(successful=False, reason=f'{param.name}={param.value!r}: {problem}')
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(validate)
    for name, spec in specs.items():
        node.declare_parameter(name, spec.default,
                               ParameterDescriptor(description=spec.description, read_only=spec.read_only))
    return {name: node.get_parameter(name).value for name in specs}


def one_of(*choices: str) -> Check:
    """The value is one of `choices`."""
    return lambda value: None if value in choices else f'must be one of {", ".join(choices)}'


def finite(value: Any) -> str | None:
    """A finite number."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return 'must be a finite number'
    return None


def positive(value: Any) -> str | None:
    """A finite number > 0."""
    return finite(value) or (None if value > 0 else 'must be > 0')


def at_least(bound: float) -> Check:
    """A finite number >= bound."""
    return lambda value: finite(value) or (None if value >= bound else f'must be >= {bound}')


def integer_at_least(bound: int) -> Check:
    """An integer (not a bool) >= bound."""
    def check(value: Any) -> str | None:
        if isinstance(value, bool) or not isinstance(value, int) or value < bound:
            return f'must be an integer >= {bound}'
        return None
    return check


def non_empty(value: Any) -> str | None:
    """A non-empty string."""
    return None if isinstance(value, str) and value.strip() else 'must be a non-empty string'


def topic_name(value: Any) -> str | None:
    """A non-empty topic or service name without spaces."""
    if not isinstance(value, str) or not value or any(c.isspace() for c in value):
        return 'must be a topic or service name without spaces'
    return None
