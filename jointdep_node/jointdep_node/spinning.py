"""The Jazzy start-and-shutdown pattern in one place: init, build the node, spin, always clean up."""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
import traceback
from collections.abc import Awaitable, Callable, Iterator
from contextlib import contextmanager
from typing import TypeVar

import rclpy
from rclpy.exceptions import InvalidParameterValueException, ParameterException
from rclpy.executors import Executor, ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Task

from jointdep_core.errors import JointdepError
from jointdep_node.rejections import Rejections

__all__ = ['STOP_SIGNALS', 'InFlight', 'StopNode', 'spin_node', 'stop_when_answered']

SPIN_END_WAIT = 5.0          # [s] the longest wait, after the context is down, for the spin thread to end
EXIT_WAIT = 5.0              # [s] the longest a stopped node's process may take to exit before it is ended
SIGNAL_PERIOD = 0.1          # [s] the longest a stop signal waits for the main thread to run its handler
ANSWER_WAIT = 5.0            # [s] the longest stop_when_answered waits for the running callbacks to return
ANSWER_GRACE = 1.0           # [s] after they returned, for the executor to send their answers (a loaded machine)
N = TypeVar('N', bound=Node)
# What stops a node cleanly: Ctrl-C (the terminal sends it to the whole foreground process group) and SIGTERM.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
# The spin of this process's node (spin_node runs one node per process): what stop_when_answered stops.
_RUNNING: list[_SpinThread] = []


def _log_rejections(name: str, node: Node) -> None:
    """Write, at exit, how many inputs of each kind the node refused (`node.rejections`), if it refused any."""
    rejections = getattr(node, 'rejections', None)
    line = rejections.exit_line() if isinstance(rejections, Rejections) else None
    if line is not None:
        rclpy.logging.get_logger(name).info(line)


class StopNode(Exception):
    """Raised from a callback to end the node's spin with exit status `code` (work done, or given up)."""

    def __init__(self, code: int, reason: str) -> None:
        super().__init__(reason)
        self.code = code


def stop_when_answered(in_flight: InFlight, code: int, reason: str) -> None:
    """End the spin of this process's node with exit status `code` once the callbacks `in_flight` counts answered.

    For a callback that must still answer (a service or a goal) when it finds the node cannot go on:
    StopNode raised in it would end the spin without its answer (and a multi-threaded executor raises
    a callback's exception only when another callback runs). The main thread waits for the callbacks,
    then ANSWER_GRACE for the executor to send their answers, then stops as for StopNode.
    """
    for spinner in _RUNNING:
        spinner.request_stop(StopNode(code, reason), in_flight)


class _SpinThread:
    """The executor spun on a daemon thread while the main thread waits for it to end or for a stop signal.

    A stop signal only ends that wait (`on_signal` raises nothing), however many arrive and whenever:
    a terminal's Ctrl-C reaches a node both directly and forwarded by `jointdep run`, and the
    KeyboardInterrupt rclpy's handler raised wherever the main thread happened to be (tearing the node
    down, exiting) ended in a traceback. The wait wakes every SIGNAL_PERIOD to look at the flag the
    handler sets: Python runs a signal's handler in the main thread only, and the kernel may deliver
    the signal to any thread (a DDS one), leaving a main thread blocked without a timeout asleep.
    The executor's workers are daemon threads (they inherit it), so none keeps the process.
    """

    def __init__(self) -> None:
        self._wake = threading.Event()       # the spin ended or a stop was requested
        self._spun = threading.Event()       # the spin ended
        self._raised: list[BaseException] = []
        self._stop: tuple[StopNode, InFlight] | None = None
        self._started = False
        self.signalled = False

    @property
    def spun(self) -> bool:
        """Whether a started spin has ended by itself (an exception or StopNode in a callback, a shutdown)."""
        return self._spun.is_set()

    def on_signal(self, _signum: int, _frame: object) -> None:
        """A stop signal (Python runs this in the main thread, between two of its steps): end the wait.

        It only sets a flag: taking a lock here (Event.set) deadlocks when a second signal interrupts the
        first one's handler while it holds that lock.
        """
        self.signalled = True

    def request_stop(self, stop: StopNode, in_flight: InFlight) -> None:
        """From any thread: end the wait, and raise `stop` once the callbacks `in_flight` counts have answered."""
        self._stop = (stop, in_flight)
        self._wake.set()

    def run(self, executor: Executor, answer: Callable[[], Task] | None = None) -> None:
        """Spin `executor` until it stops or a stop signal arrives; re-raise here what ended the spin.

        After a stop signal, `answer()` (a task on the executor, which still spins) has ANSWER_WAIT to end.
        """
        if self.signalled:
            return          # signalled while the node was being built
        self._started = True
        threading.Thread(target=self._spin, args=(executor,), name='spin', daemon=True).start()
        while not self._wake.wait(SIGNAL_PERIOD) and not self.signalled:
            pass
        if self.signalled and answer is not None and not self.spun:
            task, deadline = answer(), time.monotonic() + ANSWER_WAIT
            while not task.done() and not self.spun and time.monotonic() < deadline:
                self._spun.wait(SIGNAL_PERIOD)
            if task.done() and task.exception() is None and task.result():
                time.sleep(ANSWER_GRACE)
        if self._raised:
            raise self._raised[0]
        if self._stop is not None and not self.signalled:
            stop, in_flight = self._stop
            in_flight.wait_idle(ANSWER_WAIT, ANSWER_GRACE)
            raise stop

    def _spin(self, executor: Executor) -> None:
        try:
            executor.spin()
        except BaseException as exc:  # noqa: BLE001 (handed to the main thread, which sorts it)
            self._raised.append(exc)
        finally:
            self._spun.set()
            self._wake.set()

    def wait_ended(self, timeout: float) -> None:
        """Wait at most `timeout` [s] for a started spin to end (the context is down: it ends by itself)."""
        if self._started:
            self._spun.wait(timeout)


def spin_node(name: str, make_node: Callable[[], N], args: list[str] | None, *, threads: int = 1,
              on_interrupt: Callable[[N], None] | None = None,
              on_stop: Callable[[N], Awaitable[bool]] | None = None) -> int:
    """Run one node until a stop signal, external shutdown or StopNode; 0 on a clean stop, 2 if it could not start.

    The stop signals (STOP_SIGNALS) are handled here instead of by rclpy, whose handler shut the context
    down on a thread of its own, racing the teardown here; they stay handled until the process exits, so
    one arriving late finds nothing to interrupt. `on_interrupt` runs after the spin ends and before the
    node is destroyed (e.g. to answer a pending request with a failure); the executor's worker threads
    are joined after it. `on_stop`, for a node whose callbacks await instead of blocking, runs on the
    executor when a stop signal arrives, before the context goes down: it ends what is pending so the
    answers are sent, and returns whether it answered anything (then ANSWER_GRACE lets them leave).
    """
    spinner = _SpinThread()
    _RUNNING[:] = [spinner]
    for sig in STOP_SIGNALS:
        signal.signal(sig, spinner.on_signal)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    executor = SingleThreadedExecutor() if threads == 1 else MultiThreadedExecutor(num_threads=threads)
    node: N | None = None
    code = 0
    try:
        node = make_node()
        executor.add_node(node)
        spinner.run(executor, None if on_stop is None else lambda: executor.create_task(on_stop, node))
    except ExternalShutdownException:
        pass
    except StopNode as stop:
        code = stop.code
        if code:
            rclpy.logging.get_logger(name).error(f'stopped: {stop}')
    except (InvalidParameterValueException, ParameterException, JointdepError) as exc:
        rclpy.logging.get_logger(name).error(f'cannot start: {exc}')
        code = 2
    finally:
        if not spinner.spun:
            rclpy.try_shutdown()     # a signal or a stop request ended the wait: end the spin, as rclpy's handler did
        spinner.wait_ended(SPIN_END_WAIT)
        if node is not None and on_interrupt is not None:
            on_interrupt(node)
        if node is not None:
            _log_rejections(name, node)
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

