"""The parameters a process group passes on a node's command line arrive with their Python types, as rcl parses them."""

from __future__ import annotations

import pytest

from jointdep_node.context import PrivateNode
from jointdep_node.processes import ros_arguments

#: Strings that YAML would read as a number, a boolean or null if they were passed unquoted.
TRICKY_STRINGS = ['907258334e52', '1e5', '0x1f', '123', 'true', 'no', 'null', '~', '', "it's", '/tmp/a b/world.yaml']


@pytest.mark.parametrize('text', TRICKY_STRINGS)
def test_a_string_that_looks_like_another_type_stays_a_string(text: str) -> None:
    args = ros_arguments({'text': text, 'count': 3, 'rate': 2.5, 'flag': False, 'names': ['drawer', '1e3']},
                         {'/a': '/b'})
    with PrivateNode('arguments_probe', args=args) as probe:
        node = probe.node
        node.declare_parameter('text', 'default')
        node.declare_parameter('count', 0)
        node.declare_parameter('rate', 0.0)
        node.declare_parameter('flag', True)
        node.declare_parameter('names', ['x'])
        assert node.get_parameter('text').value == text
        assert node.get_parameter('count').value == 3
        assert node.get_parameter('rate').value == 2.5
        assert node.get_parameter('flag').value is False
        assert list(node.get_parameter('names').value) == ['drawer', '1e3']
