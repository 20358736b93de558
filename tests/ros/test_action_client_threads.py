"""Goals sent from one thread while a multi-threaded executor spins the client in others all get their answers."""

from __future__ import annotations

import sys
import threading
from pathlib import Path

import rclpy
from rclpy.executors import MultiThreadedExecutor

from jointdep_msgs.action import MoveJoints
from jointdep_node.action_client import ThreadSafeActionClient
from support import first_answer, wait_until

PEER = Path(__file__).with_name('interface_peer.py')
GOALS = 200


def _wait(future, seconds: float):  # type: ignore[no-untyped-def]
    """The future's result once an executor thread has completed it; TimeoutError if none does."""
    done = threading.Event()
    future.add_done_callback(lambda _f: done.set())
    if not done.wait(seconds):
        raise TimeoutError('no response')
    return future.result()


def test_every_goal_and_result_sent_from_another_thread_is_answered(processes, ros_namespace) -> None:
    """rclpy's own ActionClient loses a response in most runs of this test (ros2/rclpy#1123)."""
    processes.start([sys.executable, str(PEER)], name='peer')
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)      # threads switch between any two bytecodes: the window of the race is hit
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('action_threads_probe', context=context, namespace=ros_namespace)   # the peer's
    executor = MultiThreadedExecutor(num_threads=4, context=context)
    executor.add_node(node)
    stop = threading.Event()

    def spin() -> None:
        """Spin until told to stop: the executor is shut down only after this thread has left it (an executor
        shut down from another thread while it waits raises in the waiting thread)."""
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)

    spinner = threading.Thread(target=spin, daemon=True)
    spinner.start()
    try:
        client = ThreadSafeActionClient(node, MoveJoints, 'peer/move')
        assert client.wait_for_server(timeout_sec=30.0)
        # the first goal response a fresh client gets may be dropped (Fast DDS): one answered goal first
        first_answer(lambda: client.send_goal_async(MoveJoints.Goal(names=['key'], positions=[0.0])), wait_until,
                     30.0, 'goal response')
        answered = 0
        for k in range(GOALS):
            goal = MoveJoints.Goal(names=['key'], positions=[0.001 * k], max_velocity=0.5)
            handle = _wait(client.send_goal_async(goal), 30.0)
            assert handle.accepted
            result = _wait(handle.get_result_async(), 30.0).result
            assert list(result.achieved) == [0.001 * k]
            answered += 1
        assert answered == GOALS
    finally:
        sys.setswitchinterval(interval)
        stop.set()
        spinner.join(timeout=30.0)
        assert not spinner.is_alive(), 'the executor thread did not stop'
        executor.shutdown(timeout_sec=5.0)
        node.destroy_node()
        context.try_shutdown()
