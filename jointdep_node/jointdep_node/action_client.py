"""An action client whose requests may be sent from any thread while a multi-threaded executor spins it.

rclpy 7.1.6 (Jazzy) registers a request's sequence number only after the request is on the wire; an
executor thread that takes the response in between finds no such request, logs "Ignoring unexpected
goal response" and drops it, and the caller's future never completes (ros2/rclpy#1123). This client
holds one lock while a request is sent and registered, and takes it before matching responses.
"""

from __future__ import annotations

import threading
from typing import Any

from rclpy.action import ActionClient
from rclpy.task import Future

__all__ = ['ThreadSafeActionClient']


class ThreadSafeActionClient(ActionClient):
    """rclpy's ActionClient with goal, cancel and result requests registered before their responses are read."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """The arguments of rclpy.action.ActionClient."""
        self._requests = threading.Lock()
        super().__init__(*args, **kwargs)

    def send_goal_async(self, goal: Any, feedback_callback: Any = None, goal_uuid: Any = None) -> Future:
        """ActionClient.send_goal_async, sent and registered under the lock."""
        with self._requests:
            return super().send_goal_async(goal, feedback_callback, goal_uuid)

    def _cancel_goal_async(self, goal_handle: Any) -> Future:
        with self._requests:
            return super()._cancel_goal_async(goal_handle)

    def _get_result_async(self, goal_handle: Any) -> Future:
        with self._requests:
            return super()._get_result_async(goal_handle)

    async def execute(self, taken_data: Any) -> None:
        """Match the taken responses once no request is half-registered."""
        with self._requests:
            pass
        await super().execute(taken_data)
