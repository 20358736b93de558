"""The Jazzy start-and-shutdown pattern in one place: init, build the node, spin, always clean up."""

from __future__ import annotations

import os
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import rclpy
from rclpy.exceptions import InvalidParameterValueException, ParameterException
from rclpy.executors import Executor, ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.node import Node

from jointdep_core.errors import JointdepError

__all__ = ['InFlight', 'StopNode', 'spin_node']

SIGNAL_SHUTDOWN_WAIT = 2.0   # [s] the longest wait for rclpy's signal thread to shut the context down after Ctrl-C
SPIN_END_WAIT = 5.0          # [s] the longest wait, after the context is down, for the spin thread to end
EXIT_WAIT = 5.0              # [s] the longest a stopped node's process may take to exit before it is ended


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


class _SpinThread:
    """The executor spun on a daemon thread while the main thread waits for it to stop.

    Ctrl-C raises KeyboardInterrupt in the main thread wherever it is; spun there, it landed inside the
    executor's own code (once in a fresh-clone run a fake_pr2 that had seen SIGINT never exited: at
    interpreter exit its main thread waited for a non-daemon thread). Spun here, Ctrl-C only ends the
    wait, and the executor's workers are daemon threads (they inherit it), so none keeps the process.
    """

    def __init__(self, executor: Executor) -> None:
        self._executor = executor
        self._ended = threading.Event()
        self._raised: list[BaseException] = []
        self._started = False

    def run(self) -> None:
        """Spin until the executor stops; re-raise here what ended the spin (StopNode, shutdown, errors)."""
        self._started = True
        threading.Thread(target=self._spin, name='spin', daemon=True).start()
        self._ended.wait()
        if self._raised:
            raise self._raised[0]

    def _spin(self) -> None:
        try:
            self._executor.spin()
        except BaseException as exc:  # noqa: BLE001 (handed to the main thread, which sorts it)
            self._raised.append(exc)
        finally:
            self._ended.set()

    def wait_ended(self, timeout: float) -> None:
        """Wait at most `timeout` [s] for a started spin to end (the context is down: it ends by itself)."""
        if self._started:
            self._ended.wait(timeout)


def spin_node(name: str, make_node: Callable[[], Node], args: list[str] | None, *, threads: int = 1,
              on_interrupt: Callable[[Node], None] | None = None) -> int:
    """Run one node until Ctrl-C, external shutdown or StopNode; 0 on a clean stop, 2 if it could not start.

    `on_interrupt` runs after the spin ends and before the node is destroyed (e.g. to answer a
    pending request with a failure); the executor's worker threads are joined after it.
    """
    rclpy.init(args=args)
    executor = SingleThreadedExecutor() if threads == 1 else MultiThreadedExecutor(num_threads=threads)
    spinner = _SpinThread(executor)
    node: Node | None = None
    code = 0
    interrupted = False
    try:
        try:
            node = make_node()
            executor.add_node(node)
            spinner.run()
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
        spinner.wait_ended(SPIN_END_WAIT)
        if node is not None and on_interrupt is not None:
            on_interrupt(node)
        executor.shutdown(timeout_sec=5.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        _exit_within(EXIT_WAIT, name, code)
    return code


def _exit_within(timeout: float, name: str, code: int) -> None:
    """End the process with `code` if it has not exited `timeout` seconds from now, naming what held it.

    Python's exit joins the executor's worker threads, so one callback that never returns (a wait
    with no end) would keep a node that was told to stop running for ever.
    """
    def end() -> None:
        time.sleep(timeout)
        frames = sys._current_frames()
        held = [f'thread {thread.name}:\n' + ''.join(traceback.format_stack(frames[thread.ident]))
                for thread in threading.enumerate()
                if thread is not threading.current_thread() and thread.ident in frames]
        sys.stderr.write(f'[{name}] still running {timeout:g} s after it stopped; ending it. Threads:\n'
                         + '\n'.join(held))
        sys.stderr.flush()
        os._exit(code)

    threading.Thread(target=end, name='exit-watch', daemon=True).start()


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
