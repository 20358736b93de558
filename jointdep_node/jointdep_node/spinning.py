"""The Jazzy start-and-shutdown pattern in one place: init, build the node, spin, always clean up."""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Awaitable, Callable
from typing import TypeVar

import rclpy
from rclpy.exceptions import InvalidParameterValueException, ParameterException
from rclpy.clock import Clock, ClockType
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Task

from jointdep_core.errors import JointdepError
from jointdep_node.rejections import Rejections

__all__ = ['STOP_SIGNALS', 'StopNode', 'spin_node', 'stop_soon']

SPIN_END_WAIT = 5.0          # [s] the longest wait, after the context is down, for the spin thread to end
SIGNAL_PERIOD = 0.1          # [s] the longest a stop signal waits for the main thread to run its handler
ANSWER_WAIT = 5.0            # [s] the longest a stop signal waits for a node's pending requests to be answered
ANSWER_GRACE = 1.0           # [s] after they were answered, for the answers to leave (a loaded machine)
N = TypeVar('N', bound=Node)
# What stops a node cleanly: Ctrl-C (the terminal sends it to the whole foreground process group) and SIGTERM.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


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


def stop_soon(node: Node, code: int, reason: str) -> None:
    """End the node's spin with exit status `code` ANSWER_GRACE seconds from now (StopNode from a timer).

    For a callback that must still answer (a service or a goal) when it finds the node cannot go on:
    StopNode raised in it would end the spin without its answer; this one returns its answer first.
    """
    def stop() -> None:
        raise StopNode(code, reason)

    node.create_timer(ANSWER_GRACE, stop, clock=Clock(clock_type=ClockType.STEADY_TIME))


class _SpinThread:
    """The executor spun on a daemon thread while the main thread waits for it to end or for a stop signal.

    A stop signal only ends that wait (`on_signal` raises nothing), however many arrive and whenever:
    a terminal's Ctrl-C reaches a node both directly and forwarded by `jointdep run`, and the
    KeyboardInterrupt rclpy's handler raised wherever the main thread happened to be (tearing the node
    down, exiting) ended in a traceback. The wait wakes every SIGNAL_PERIOD to look at the flag the
    handler sets: Python runs a signal's handler in the main thread only, and the kernel may deliver
    the signal to any thread (a DDS one), leaving a main thread blocked without a timeout asleep.
    The spin thread is a daemon, so a callback that never returns does not keep the process.
    """

    def __init__(self) -> None:
        self._spun = threading.Event()       # the spin ended
        self._raised: list[BaseException] = []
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

    def run(self, executor: Executor, answer: Callable[[], Task] | None = None) -> None:
        """Spin `executor` until it stops or a stop signal arrives; re-raise here what ended the spin.

        After a stop signal, `answer()` (a task on the executor, which still spins) has ANSWER_WAIT to end.
        """
        if self.signalled:
            return          # signalled while the node was being built
        self._started = True
        threading.Thread(target=self._spin, args=(executor,), name='spin', daemon=True).start()
        while not self._spun.wait(SIGNAL_PERIOD) and not self.signalled:
            pass
        if self.signalled and answer is not None and not self.spun:
            task, deadline = answer(), time.monotonic() + ANSWER_WAIT
            while not task.done() and not self.spun and time.monotonic() < deadline:
                self._spun.wait(SIGNAL_PERIOD)
            if task.done() and task.exception() is None and task.result():
                time.sleep(ANSWER_GRACE)
        if self._raised:
            raise self._raised[0]

    def _spin(self, executor: Executor) -> None:
        try:
            executor.spin()
        except BaseException as exc:  # noqa: BLE001 (handed to the main thread, which sorts it)
            self._raised.append(exc)
        finally:
            self._spun.set()

    def wait_ended(self, timeout: float) -> None:
        """Wait at most `timeout` [s] for a started spin to end (the context is down: it ends by itself)."""
        if self._started:
            self._spun.wait(timeout)


def spin_node(name: str, make_node: Callable[[], N], args: list[str] | None, *,
              on_stop: Callable[[N], Awaitable[bool]] | None = None) -> int:
    """Run one node until a stop signal, external shutdown or StopNode; 0 on a clean stop, 2 if it could not start.

    The stop signals (STOP_SIGNALS) are handled here instead of by rclpy, whose handler shut the context
    down on a thread of its own, racing the teardown here; they stay handled until the process exits, so
    one arriving late finds nothing to interrupt. One single-threaded executor runs every callback (they
    await, never block: jointdep_node.waits). `on_stop` runs on it when a stop signal arrives, before
    the context goes down: it ends what is pending (a goal, a request) so the answers are sent, and
    returns whether there was any (then ANSWER_GRACE lets them leave).
    """
    spinner = _SpinThread()
    for sig in STOP_SIGNALS:
        signal.signal(sig, spinner.on_signal)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    executor = SingleThreadedExecutor()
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
            rclpy.try_shutdown()     # a signal ended the wait: end the spin, as rclpy's handler did
        spinner.wait_ended(SPIN_END_WAIT)
        if node is not None:
            _log_rejections(name, node)
        executor.shutdown(timeout_sec=5.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code
