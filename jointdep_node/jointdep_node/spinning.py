"""The Jazzy start-and-shutdown pattern in one place: init, build the node, spin, always clean up."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import rclpy
from rclpy.exceptions import InvalidParameterValueException, ParameterException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.node import Node

from jointdep_core.errors import JointdepError

__all__ = ['InFlight', 'StopNode', 'spin_node']

SIGNAL_SHUTDOWN_WAIT = 2.0   # [s] the longest wait for rclpy's signal thread to shut the context down after Ctrl-C


class StopNode(Exception):
    """Raised from a callback to end the node's spin with exit status `code` (work done, or given up)."""

    def __init__(self, code: int, reason: str) -> None:
        super().__init__(reason)
        self.code = code


def _await_signal_shutdown() -> None:
    """After Ctrl-C, let rclpy's signal thread shut the context down before the node is torn down.

    rclpy's SIGINT handler raises KeyboardInterrupt in the main thread and shuts the context down on a
    thread of its own; destroying the node or shutting down meanwhile races it (seen once each in about
    30 suites: RCLError 'rcl_shutdown already called', and a SIGSEGV in a thread without Python frames).
    """
    deadline = time.monotonic() + SIGNAL_SHUTDOWN_WAIT
    while rclpy.ok() and time.monotonic() < deadline:
        time.sleep(0.01)


def spin_node(name: str, make_node: Callable[[], Node], args: list[str] | None, *, threads: int = 1,
              on_interrupt: Callable[[Node], None] | None = None) -> int:
    """Run one node until Ctrl-C, external shutdown or StopNode; 0 on a clean stop, 2 if it could not start.

    `on_interrupt` runs after the spin ends and before the node is destroyed (e.g. to answer a
    pending request with a failure); the executor's worker threads are joined after it.
    """
    rclpy.init(args=args)
    executor = SingleThreadedExecutor() if threads == 1 else MultiThreadedExecutor(num_threads=threads)
    node: Node | None = None
    code = 0
    interrupted = False
    try:
        try:
            node = make_node()
            executor.add_node(node)
            executor.spin()
        except KeyboardInterrupt:
            interrupted = True
        except ExternalShutdownException:
            pass
        except StopNode as stop:
            code = stop.code
        except (InvalidParameterValueException, ParameterException, JointdepError) as exc:
            rclpy.logging.get_logger(name).error(f'cannot start: {exc}')
            code = 2
        except Exception:
            # Ctrl-C while the node was being built shuts the context down under rclpy calls: a clean stop
            if rclpy.ok():
                raise
    except KeyboardInterrupt:
        interrupted = True  # Ctrl-C (rclpy's handler raises it), possibly inside the handlers above
    finally:
        if interrupted:
            _await_signal_shutdown()
        if node is not None and on_interrupt is not None:
            on_interrupt(node)
        executor.shutdown(timeout_sec=5.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


class InFlight:
    """Counts callbacks still running, so a node can let them send their answer before it is destroyed.

    (Jazzy's MultiThreadedExecutor.shutdown does not wait for running callbacks.)
    """

    def __init__(self) -> None:
        self._count = 0
        self._idle = threading.Condition()

    @contextmanager
    def track(self) -> Iterator[None]:
        """Count the enclosed block as one running callback."""
        with self._idle:
            self._count += 1
        try:
            yield
        finally:
            with self._idle:
                self._count -= 1
                self._idle.notify_all()

    def wait_idle(self, timeout: float, grace: float = 0.1) -> bool:
        """Wait until no callback runs, then `grace` seconds for the executor to send their results."""
        with self._idle:
            idle = self._idle.wait_for(lambda: self._count == 0, timeout)
        if idle:
            time.sleep(grace)
        return idle
