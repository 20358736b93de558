"""A node of its own for a command-line verb or a test: private context, node and executor, always cleaned up."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from jointdep_node.interrupts import deferred, held, undeferred

__all__ = ['PrivateNode']


class PrivateNode:
    """`with PrivateNode('name') as probe:` a node on a private context, spun on demand by this thread.

    rclpy's signal handlers are left alone (`SignalHandlerOptions.NO`), so Ctrl-C stays a
    KeyboardInterrupt of the caller, which can stop its children in order; in a command
    (jointdep_node.interrupts) it is raised where this class spins or closes, never inside an rclpy call,
    neither of this class nor of the caller (creating a subscription on `node`).
    """

    def __init__(self, name: str, *, domain_id: int | None = None, namespace: str | None = None,
                 args: list[str] | None = None, **node_options: Any) -> None:
        """`node_options` go to rclpy.create_node (e.g. enable_rosout=False for a recorder)."""
        self.context = rclpy.Context()
        self._deferred = deferred()
        kwargs: dict[str, Any] = {'context': self.context, 'signal_handler_options': SignalHandlerOptions.NO,
                                  'args': args}
        if domain_id is not None:
            kwargs['domain_id'] = domain_id
        try:
            with held():
                rclpy.init(**kwargs)
                self.node: Node = rclpy.create_node(name, context=self.context, namespace=namespace or '',
                                                    **node_options)
                self.executor = SingleThreadedExecutor(context=self.context)
                self.executor.add_node(self.node)
        except BaseException:
            self.context.try_shutdown()
            self._undefer()
            raise

    def __enter__(self) -> PrivateNode:
        """The probe itself."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Destroy the node and shut the context down."""
        self.close()

    def spin(self, seconds: float) -> None:
        """Handle callbacks for about `seconds`."""
        deadline = time.monotonic() + seconds
        while True:
            self._spin_once(max(0.0, min(0.05, deadline - time.monotonic())))
            if time.monotonic() >= deadline:
                return

    def spin_until(self, predicate: Callable[[], object], timeout: float) -> bool:
        """Handle callbacks until `predicate()` is true or `timeout` seconds have passed; its last value."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            self._spin_once(0.02)
        return bool(predicate())

    def _spin_once(self, timeout: float) -> None:
        """Handle at most one callback, waiting at most `timeout` seconds; a Ctrl-C is raised after it."""
        with held():
            self.executor.spin_once(timeout_sec=timeout)

    def wait_future(self, future: Any, timeout: float, what: str = 'answer') -> Any:
        """Spin until an rclpy future is done and return its result; TimeoutError naming `what` if it is not."""
        if not self.spin_until(future.done, timeout):
            raise TimeoutError(f'no {what} within {timeout:g} s')
        return future.result()

    def close(self) -> None:
        """Destroy the node and shut the private context down (safe to call twice)."""
        try:
            with held():
                if self.context.ok():
                    self.executor.shutdown()
                    self.node.destroy_node()
                self.context.try_shutdown()
        finally:
            self._undefer()

    def _undefer(self) -> None:
        """End the deferral of Ctrl-C this node began, once."""
        if self._deferred:
            self._deferred = False
            undeferred()
