"""Episodes as Ray tasks on a cluster (`jointdep experiment --cluster ADDRESS`); Ray is imported only here."""

from __future__ import annotations

import importlib
import os
import socket
import threading
from collections import Counter
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, Future
from contextlib import contextmanager
from types import ModuleType
from typing import Any

from jointdep_core.allocator import keep_freed_memory
from jointdep_sim.experiment.errors import ExperimentError

__all__ = ['LOCAL', 'MAX_RETRIES', 'RayExecutor', 'ray_executor']

LOCAL = 'local'         # --cluster local: start a Ray instance of this machine for the run (Ray's own address name)
MAX_RETRIES = 3         # reruns of an episode whose worker or node died (a raised error is never retried)
LOOPBACK_ONLY = 'RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER'    # '0': Ray's single-machine mode, every address on loopback
CONNECT_TIMEOUT = 10.0  # [s] wall: to reach a head at HOST:PORT (Ray itself retries for minutes)
INSTALL_HINT = ("pip install \"$(grep -m1 '^ray==' requirements.txt)\" into the workspace's venv "
                '(`make setup` installs every pin)')


def _import_ray(address: str) -> ModuleType:
    """The `ray` module, or an error saying how to install it; for `local`, one that serves on loopback only."""
    if address == LOCAL:
        os.environ.setdefault(LOOPBACK_ONLY, '0')
    try:
        return importlib.import_module('ray')
    except ImportError as exc:
        raise ExperimentError(f'--cluster needs Ray, which is not installed ({exc}): {INSTALL_HINT}') from exc


def _check_reachable(address: str) -> None:
    """Refuse a HOST:PORT where nothing answers, at once; other addresses (`auto`, `ray://...`) are Ray's to judge."""
    host, colon, port = address.rpartition(':')
    if not colon or not port.isdigit() or '://' in address:
        return
    try:
        socket.create_connection((host, int(port)), timeout=CONNECT_TIMEOUT).close()
    except OSError as exc:
        raise ExperimentError(f'--cluster {address}: no Ray head answers there ({exc}); start one with '
                              '`ray start --head` (docs/cluster.md)') from exc


def _on_node(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> tuple[Any, str]:
    """Run `fn` in a Ray worker; return its result and the id of the node it ran on.

    A graph episode starts its node graph on this node, in a namespace of its own: its DDS discovery is
    kept to this host unless the node's environment says otherwise.
    """
    ray = importlib.import_module('ray')
    keep_freed_memory()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    return fn(*args, **kwargs), ray.get_runtime_context().get_node_id()


class RayExecutor(Executor):
    """Submits each call as a Ray task (retried on other nodes if its node dies); counts episodes per node."""

    def __init__(self, ray: ModuleType) -> None:
        """Use the Ray connection of this process (`ray.init` done)."""
        self._ray = ray
        self._task = ray.remote(max_retries=MAX_RETRIES, retry_exceptions=False)(_on_node)
        self._done: Counter[str] = Counter()
        self._lock = threading.Lock()

    def submit(self, fn: Any, /, *args: Any, **kwargs: Any) -> Future[Any]:
        """A future of `fn(*args, **kwargs)` run on some node of the cluster."""
        outer: Future[Any] = Future()
        inner = self._task.remote(fn, *args, **kwargs).future()
        inner.add_done_callback(lambda finished: self._deliver(finished, outer))
        return outer

    def _deliver(self, finished: Future[tuple[Any, str]], outer: Future[Any]) -> None:
        """Hand a task's result (or its error, named) to `outer` and count it for its node."""
        try:
            result, node = finished.result()
        except self._ray.exceptions.RayTaskError as exc:      # the episode itself raised: its own error
            outer.set_exception(exc.cause if isinstance(exc.cause, BaseException) else exc)
            return
        except self._ray.exceptions.RayError as exc:          # lost beyond MAX_RETRIES: nodes or workers died
            outer.set_exception(ExperimentError(
                f'an episode was lost on the cluster after {MAX_RETRIES} retries: {exc}; finished episodes '
                'are kept, run the same command again to run the rest'))
            return
        with self._lock:
            self._done[node] += 1
        outer.set_result(result)

    def describe(self) -> str:
        """The alive nodes with the episodes each finished so far, e.g. `nodes 10.0.0.2/1a2b3c: 4, 10.0.0.3/...`."""
        with self._lock:
            done = dict(self._done)
        alive = [(node['NodeManagerAddress'], node['NodeID']) for node in self._ray.nodes() if node['Alive']]
        return 'nodes ' + ', '.join(f'{address}/{node[:6]}: {done.get(node, 0)}' for address, node in sorted(alive))


@contextmanager
def ray_executor(address: str, *, cpus: int) -> Iterator[RayExecutor]:
    """Connect to the Ray cluster at `address` (`local`: start one here with `cpus` CPUs) for the run."""
    _check_reachable(address)
    ray = _import_ray(address)
    settings: dict[str, Any] = {'address': address, 'logging_level': 'WARNING', 'log_to_driver': False}
    if address == LOCAL:
        settings.update(num_cpus=cpus, include_dashboard=False)
    try:
        ray.init(**settings)
    except (ConnectionError, ValueError, RuntimeError) as exc:
        raise ExperimentError(f'--cluster {address}: cannot connect to a Ray cluster there: {exc}') from exc
    try:
        yield RayExecutor(ray)
    finally:
        ray.shutdown()
