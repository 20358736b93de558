"""A node run by spin_node whose one callback is slow or never returns: what Ctrl-C does to it.

`python callback_node.py finish|hang`: a timer's first call prints 'callback started', then
either works 1 s and prints 'callback finished', or waits forever.
"""

from __future__ import annotations

import sys
import threading
import time

from rclpy.node import Node

from jointdep_node.spinning import spin_node

WORK = 1.0   # [s] of the finishing callback, begun before Ctrl-C and expected to end after it


class CallbackNode(Node):
    """One timer whose first call is the slow or endless callback."""

    def __init__(self, finish: bool) -> None:
        super().__init__('callback_node')
        self._finish = finish
        self._called = False
        self._never = threading.Event()
        self.create_timer(0.05, self._once)

    def _once(self) -> None:
        if self._called:
            return
        self._called = True
        print('callback started', flush=True)
        if not self._finish:
            self._never.wait()
        deadline = time.monotonic() + WORK
        while time.monotonic() < deadline:
            time.sleep(0.01)
        print('callback finished', flush=True)


if __name__ == '__main__':
    sys.exit(spin_node('callback_node', lambda: CallbackNode(sys.argv[1] == 'finish'), None))
