"""`python wait_ready.py TIMEOUT NODE...`: exit 0 once every NODE (in $ROS_NAMESPACE) says it is ready on its
latched `~/ready`, 1 after TIMEOUT seconds, naming what each one still waits for.

For a test that must wait for a node it cannot reach itself (in another network namespace).
"""

from __future__ import annotations

import os
import sys

from jointdep_node.context import PrivateNode
from jointdep_node.readiness import wait_ready


def main(argv: list[str]) -> int:
    """0: all ready; 1: not within the timeout."""
    timeout, names = float(argv[0]), argv[1:]
    with PrivateNode('wait_ready', namespace=os.environ.get('ROS_NAMESPACE', '')) as probe:
        try:
            wait_ready(probe, names, timeout)
        except TimeoutError as exc:
            print(exc, file=sys.stderr)
            return 1
    print('ready: ' + ', '.join(names))
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
