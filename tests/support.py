"""Helpers for tests that start processes: a process group that always stops, and polling.

Every test's graph lives in a ROS domain and a namespace of its own (`claim_domain`, `graph_namespace`):
the domain keeps tests apart from each other, the namespace keeps them apart from a graph someone
started by hand on the same domain id (it has the default names, /jointdep/...).
"""

from __future__ import annotations

import functools
import secrets
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from jointdep_node import processes
from jointdep_node.context import PrivateNode
from jointdep_node.domains import claim_domain as claim_domain_of
from jointdep_node.handshake import RESEND_PERIOD, Handshake
from jointdep_node.moves import Refusal, Refusals
from jointdep_ros.explore_run import graph_remaps

NODE_SCRIPTS = Path(__file__).resolve().parent / 'ros'     # the tests' own node scripts (interface_peer.py, ...)
NODE_PACKAGES = ('jointdep_ros', 'jointdep_sim')
NODE_VERBS = (('run',), ('oracle', 'serve'))              # `jointdep` verbs whose trailing arguments reach a node


def graph_namespace() -> str:
    """A namespace no other graph uses (`/t` and 12 random hex digits), for one test's nodes and probes."""
    return '/t' + secrets.token_hex(6)


def namespace_arguments(namespace: str) -> list[str]:
    """The ROS arguments that move a node into `namespace`, its /clock included (as `jointdep explore` does)."""
    return processes.ros_arguments({}, graph_remaps(namespace)) if namespace else []


@functools.cache
def _node_executables() -> frozenset[str]:
    return frozenset(str(processes.find_executable(package, name))
                     for package in NODE_PACKAGES for name in processes.executables(package))


def starts_a_node(args: Sequence[str]) -> bool:
    """Whether `args` run a ROS node that reads ROS arguments: a package's executable, `jointdep run` or
    `jointdep oracle serve`, or one of the tests' node scripts. `jointdep` verbs that make nodes of their
    own (explore, belief, reset, oracle query) take the namespace from ROS_NAMESPACE instead."""
    if not args:
        return False
    if args[0] == 'jointdep':
        return any(tuple(args[1:1 + len(verb)]) == verb for verb in NODE_VERBS)
    if args[0] == sys.executable and len(args) > 1:
        return Path(args[1]).resolve().parent == NODE_SCRIPTS
    return args[0] in _node_executables()


def in_namespace(args: Sequence[str], namespace: str) -> list[str]:
    """`args` with the node they start moved into `namespace`, if they start one (`starts_a_node`).

    The arguments go last: rcl takes the first `__ns` rule, so a test that names a namespace of its own
    (e.g. `f'{namespace}/cabinet1'`) keeps it.
    """
    return [*args, *namespace_arguments(namespace)] if namespace and starts_a_node(args) else list(args)


class ProcessGroup(processes.ProcessGroup):
    """The project's process group with the tests' shorthand: `start` returns the Popen, logs by process.

    Every node it starts runs in the test's namespace (`in_namespace`, from ROS_NAMESPACE of its env).
    """

    def start(self, args: Sequence[str], *, name: str | None = None, stdin: Any = None,  # type: ignore[override]
              env: dict[str, str] | None = None, terminal: bool = False) -> subprocess.Popen[bytes]:
        """Start `args` (stdout and stderr to `<name>.log`) in its own session, tied to this process."""
        namespace = (env if env is not None else self.env).get('ROS_NAMESPACE', '')
        return super().start(in_namespace(args, namespace), name=name, stdin=stdin, env=env,
                             terminal=terminal).process

    def _child(self, proc: subprocess.Popen[bytes]) -> processes.Child:
        for child in self.children:
            if child.process is proc:
                return child
        raise KeyError(proc)

    def output(self, proc: subprocess.Popen[bytes]) -> str:  # type: ignore[override]
        """Everything the process has written so far."""
        return self._child(proc).output()

    def stop(self, proc: subprocess.Popen[bytes], timeout: float = 10.0) -> int:  # type: ignore[override]
        """SIGINT, then SIGKILL after `timeout`; returns the exit code."""
        return super().stop(self._child(proc), timeout)

    @property
    def procs(self) -> list[tuple[subprocess.Popen[bytes], Path]]:
        """(process, log) of every child started."""
        return [(child.process, child.log) for child in self.children if child.log is not None]


DOMAINS = range(1, 233)      # the ROS domain ids whose DDS ports fit the default port mapping


def claim_domain() -> tuple[int, int]:
    """A random ROS domain id no other test (or replay) on this machine holds, and the locked descriptor holding it."""
    return claim_domain_of(DOMAINS)


def wait_until(predicate: Any, timeout: float, interval: float = 0.05) -> bool:
    """Poll `predicate` until it is true or `timeout` seconds have passed."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(interval)
    return bool(predicate())


def first_answer(send: Any, wait: Callable[[Callable[[], bool], float], bool], timeout: float,
                 what: str = 'answer') -> tuple[Any, list[Any]]:
    """Call `send()` (it returns a future) again every RESEND_PERIOD until one future is done: that one and all.

    A server may drop its response to a client whose reader it has not matched yet (Fast DDS: "failed to
    send response (timeout)"), which the client's wait_for_service cannot see (jointdep_node.handshake).

    `wait(predicate, seconds)` handles callbacks until the predicate holds (a probe's spin, or a poll while
    other threads spin). Only for requests a server may serve twice without harm; TimeoutError naming
    `what` after `timeout` s.
    """
    deadline = time.monotonic() + timeout
    futures: list[Any] = []
    while True:
        futures.append(send())
        left = deadline - time.monotonic()
        if wait(lambda: any(f.done() for f in futures), min(RESEND_PERIOD, max(0.0, left))) or left <= RESEND_PERIOD:
            break
    done = next((f for f in futures if f.done()), None)
    if done is None:
        raise TimeoutError(f'no {what} within {timeout:g} s ({len(futures)} requests sent)')
    return done, futures


class RosProbe(PrivateNode):
    """A node in the test process on the test's domain and in its namespace, with a private context and executor.

    Names a test gives it relative (`jointdep/oracle/query`, `clock`) resolve in the test's namespace,
    where the test's nodes are; absolute ones stay where they are.
    """

    def __init__(self, name: str, namespace: str = '', **node_options: Any) -> None:
        super().__init__(name, namespace=namespace or None, **node_options)
        self.namespace = namespace

    def first_answer(self, send: Any, timeout: float, what: str = 'answer') -> tuple[Any, list[Any]]:
        """`first_answer` with this probe's executor handling the callbacks."""
        return first_answer(send, self.spin_until, timeout, what)

    def goal_responses_reach(self, client: Any, timeout: float) -> None:
        """Send MoveJoints goals the server turns down without acting on them until one is answered
        (Handshake): the first real goal's response is then not the one a fresh client may lose."""
        self._handshake(Handshake.for_goals(client), timeout)

    def responses_reach(self, client: Any, timeout: float) -> None:
        """As goal_responses_reach, for a QueryLockingState service (requests naming no joint)."""
        self._handshake(Handshake.for_requests(client), timeout)

    def _handshake(self, handshake: Handshake, timeout: float) -> None:
        if not self.spin_until(handshake.answered, timeout):
            raise TimeoutError(f'none of {handshake.sent} refused requests answered within {timeout:g} s')

    def rejected(self, client: Any, refusals: Refusals, goal: Any, timeout: float) -> Refusal:
        """The refusal of a MoveJoints goal the server must reject at its goal response (AssertionError if it
        accepts the goal), as a client reads it (jointdep_node.moves.Refusals)."""
        handle = self.wait_future(client.send_goal_async(goal), timeout, 'goal response')
        assert not handle.accepted, f'accepted: {goal}'
        heard: list[Refusal] = []

        def reason() -> bool:
            refused = refusals.of(handle)
            if refused is not None:
                heard.append(refused)
            return bool(heard)

        if not self.spin_until(reason, timeout):
            raise TimeoutError(f'no refusal of {goal} within {timeout:g} s')
        return heard[0]

    def call(self, client: Any, request: Any, timeout: float) -> Any:
        """The answer to an idempotent service request (sent again until answered); the other copies withdrawn."""
        done, futures = self.first_answer(lambda: client.call_async(request), timeout)
        for future in futures:
            if future is not done:
                client.remove_pending_request(future)
        return done.result()
