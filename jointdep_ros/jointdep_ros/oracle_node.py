"""The locking-state oracle `jointdep/oracle/query`: the simulator's ground truth, the person at the terminal, or touch.

No request blocks the one executor thread: every request is served by a coroutine that awaits
(jointdep_node.waits). Backend `sim` awaits the simulator's answer, at most `timeout`, so any number
can be pending. Backend `human` asks one question at a time (a person answers one at a time): the
service is in a mutually exclusive callback group of its own, which rclpy holds until the coroutine
returns, so later requests wait in the executor until the person has answered the current one; once
its input has ended (a pipe of answers used up, Ctrl-D), the node answers failure, says so once and
stops with exit status 1, as nobody is left to answer. Backend `probe` finds out by touch
(probe_backend.py, jointdep_core.probe): a small force-limited push of the joint through MoveJoints,
watched on the joint states, and back; like the person, the probe (one arm) answers one request at a
time in a mutually exclusive group of its own. A stop signal answers a pending request with a failure
before the node goes.

Every answer carries `p_wrong`, its probability of being wrong: 0 from the simulator, the parameter
`human_p_wrong` from a person, the probe's own calibrated value from a probe.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Awaitable, Callable

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import JointState

from jointdep_core.probe import ProbeDecision, ProbeError, ProbeSettings
from jointdep_core.world import load_world
from jointdep_msgs.srv import QueryLockingState
from jointdep_node.handshake import is_refused_query
from jointdep_node.names import JOINT_STATES, ORACLE, SIM_LOCKING_STATE, SIM_MOVE
from jointdep_node.parameters import Spec, at_least, declare_all, one_of, positive, topic_name
from jointdep_node.qos import latest_qos, service_qos
from jointdep_node.readiness import Readiness
from jointdep_node.rejections import WARN_PERIOD, Rejections
from jointdep_node.spinning import spin_node
from jointdep_node.waits import Waits
from jointdep_ros.probe_backend import ProbeBackend, probe_qos
from jointdep_ros.terminal import END_OF_INPUT, Terminal, parse_locking_answer, stop_at_end_of_input
from jointdep_ros.validation import JointRules, JointStateSample, Rejection, validate_joint_name, validate_joint_state

__all__ = ['NO_JOINT_STATES', 'PARAMETERS', 'OracleNode', 'main']

# The start of the failure message of a human oracle that has not seen a configuration yet.
NO_JOINT_STATES = 'no joint states yet'


def _p_wrong(value: object) -> str | None:
    """A probability in [0, 0.5)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value < 0.5:
        return 'need a probability in [0, 0.5)'
    return None


_PROBE = ProbeSettings()
# The probe's parameters (probe_<name>, defaults from jointdep_core.probe.ProbeSettings, calibrated on Tab. II).
_PROBE_TEXT = {
    'distance_revolute': 'how far the probe turns a revolute joint [rad] (below 2 bins: never re-learns borders)',
    'distance_prismatic': 'how far the probe pushes a prismatic joint [m] (below 2 bins)',
    'speed_revolute': 'probe speed of revolute joints [rad/s]',
    'speed_prismatic': 'probe speed of prismatic joints [m/s]',
    'force_limit_revolute': 'torque along the joint at which a push that has not given stops: locked [N m]',
    'force_limit_prismatic': 'force along the joint at which a push that has not given stops: locked [N]',
    'free_share': 'share of the probe distance a joint must give to count as unlocked',
    'p_wrong_floor': 'probability that a clear probe is wrong (calibrated; see docs/extensions.md "A probing oracle")',
    'settle_time': 'the joint still this long after the probe before answering [s]',
    'motion_timeout': 'longest push or return [s of ROS time]; then the probe fails',
}


# Every parameter of the node, with its default and check (config/*.yaml and the launch file use these).
PARAMETERS: dict[str, Spec] = {
        'backend': Spec('sim', 'sim: forward to the simulator; human: ask the person at this terminal; probe: find '
                        'out by touch (MoveJoints and joint states; needs world)',
                        one_of('sim', 'human', 'probe'), read_only=True),
        'human_p_wrong': Spec(0.02, "probability that a person's answer is wrong (a mistyped l or u), told to "
                                    'the belief with every human answer', _p_wrong, read_only=True),
        'move_action': Spec(SIM_MOVE, 'MoveJoints server the probe pushes with (relative name)',
                            topic_name, read_only=True),
        **{f'probe_{name}': Spec(getattr(_PROBE, name), text, positive if name != 'p_wrong_floor' else _p_wrong,
                                 read_only=True) for name, text in _PROBE_TEXT.items()},
        'sim_service': Spec(SIM_LOCKING_STATE, 'ground-truth service of the simulator (relative name)',
                            topic_name, read_only=True),
        'timeout': Spec(5.0, 'seconds to wait for the simulator (service discovery and answer)', positive),
        'joint_states_topic': Spec(JOINT_STATES, 'configuration shown to the person (human backend)',
                                   topic_name, read_only=True),
        'world': Spec('', "world name or file: requests and joint states are checked against its joints and "
                          "limits ('' = the joints the joint states or the simulator name)", read_only=True),
        'limit_tolerance': Spec(0.05, 'a joint state this far outside the limits [rad or m] is clipped, '
                                      'farther is rejected', at_least(0.0), read_only=True),
        'warn_period': WARN_PERIOD,
}


def _failure(message: str) -> QueryLockingState.Response:
    """An answer that is not an answer: success false and the reason."""
    return QueryLockingState.Response(success=False, message=message)


class OracleNode(Node):
    """Serves QueryLockingState with backend `sim` (forwarded, with a timeout) or `human` (asked at stdin)."""

    def __init__(self) -> None:
        super().__init__('oracle_node')
        params = declare_all(self, PARAMETERS)
        self.backend: str = params['backend']
        world = load_world(params['world']) if params['world'] else None
        self._rules = (JointRules.from_world(world, tolerance=float(params['limit_tolerance'])) if world is not None
                       else JointRules(tolerance=float(params['limit_tolerance'])))
        self._world_names = world.names if world is not None else None
        self._group = ReentrantCallbackGroup()
        self._state: dict[str, float] = {}
        self.rejections = Rejections.of(self)
        self._states_topic = self.resolve_topic_name(params['joint_states_topic'])
        self._stopping = False
        self._waits = Waits(self)
        self._terminal: Terminal | None = None
        self._pending = 0                  # requests being answered
        self._probe: ProbeBackend | None = None
        # the sim backend needs nothing at its start (the simulator is waited for per query); the others the joints
        self._readiness = (Readiness(self) if self.backend == 'sim' else
                           Readiness(self, states=f'joint states on {self._states_topic}'))
        if self.backend == 'probe':
            if world is None:
                raise ProbeError('backend probe: the world parameter must name the world (its joints\' types and '
                                 'limits decide each push)')
            settings = ProbeSettings(**{name: float(params[f'probe_{name}']) for name in _PROBE_TEXT})
            self._probe = ProbeBackend(self, world, settings, move_action=params['move_action'],
                                       timeout=float(params['timeout']), group=self._group,
                                       stopping=lambda: self._stopping, waits=self._waits)
            self.create_subscription(JointState, params['joint_states_topic'], self._on_joint_state,
                                     probe_qos(), callback_group=self._group)
            self.create_service(QueryLockingState, ORACLE, self._on_probe_query, qos_profile=service_qos(),
                                callback_group=MutuallyExclusiveCallbackGroup())
        elif self.backend == 'sim':
            self._client = self.create_client(QueryLockingState, params['sim_service'], qos_profile=service_qos(),
                                              callback_group=self._group)
            self._sim_name = self.resolve_service_name(params['sim_service'])
            self.create_service(QueryLockingState, ORACLE, self._on_sim_query, qos_profile=service_qos(),
                                callback_group=self._group)
        else:
            self._terminal = Terminal(sys.stdin, sys.stdout, self._waits)
            self.create_subscription(JointState, params['joint_states_topic'], self._on_joint_state,
                                     latest_qos(), callback_group=self._group)
            self.create_service(QueryLockingState, ORACLE, self._on_human_query, qos_profile=service_qos(),
                                callback_group=MutuallyExclusiveCallbackGroup())
        states = f"joint states from {self.resolve_topic_name(params['joint_states_topic'])}"
        source = (f'forwarding to {self._sim_name}' if self.backend == 'sim'
                  else f'pushing with {self._probe.move_name}, {states}' if self._probe is not None else states)
        self.get_logger().info(f'serving {self.resolve_service_name(ORACLE)} with backend {self.backend} ({source})')

    # --- joint states (human backend) ------------------------------------------------------------
    def _on_joint_state(self, msg: JointState) -> None:
        sample = validate_joint_state(msg, self._rules)
        if isinstance(sample, Rejection):
            self.rejections.reject(self._states_topic, sample)
            return
        self._remember(sample)

    def _remember(self, sample: JointStateSample) -> None:
        if self._probe is not None:
            self._probe.on_joint_state(sample)
        self._state.update(sample.as_dict())
        self._readiness.met('states')

    def _configuration(self) -> tuple[list[str], list[float]]:
        """The last known position of every joint (world order with a world, else first-seen order)."""
        state = self._state
        names = [n for n in self._world_names if n in state] if self._world_names is not None else list(state)
        return names, [state[n] for n in names]

    # --- requests --------------------------------------------------------------------------------
    async def _on_sim_query(self, request: QueryLockingState.Request,
                            response: QueryLockingState.Response) -> QueryLockingState.Response:
        return await self._answer(request.joint, self._ask_sim)

    async def _on_probe_query(self, request: QueryLockingState.Request,
                              response: QueryLockingState.Response) -> QueryLockingState.Response:
        return await self._answer(request.joint, self._ask_probe)

    async def _on_human_query(self, request: QueryLockingState.Request,
                              response: QueryLockingState.Response) -> QueryLockingState.Response:
        return await self._answer(request.joint, self._ask_person)

    async def _answer(self, joint: str, ask: Callable[[str], Awaitable[QueryLockingState.Response]]
                      ) -> QueryLockingState.Response:
        """The answer to a request for `joint`: a failure if it cannot be asked, else what `ask` says; reported."""
        self._pending += 1
        try:
            problem = self._check_request(joint)
            answer = _failure(problem) if problem is not None else await ask(joint)
        finally:
            self._pending -= 1
        return self._report(joint, answer)

    async def _ask_probe(self, joint: str) -> QueryLockingState.Response:
        if self._probe is None:
            return _failure('no probe')
        if self._stopping:
            return _failure('the oracle is shutting down')
        outcome = await self._probe.probe(joint)
        if not isinstance(outcome, ProbeDecision):
            return _failure(outcome.describe())
        self.get_logger().info(f'probe of {outcome.describe()}')
        names, positions = self._probe.configuration()
        return QueryLockingState.Response(success=True, locked=outcome.locked, names=names, positions=positions,
                                          p_wrong=outcome.p_wrong)

    def _report(self, joint: str, answer: QueryLockingState.Response) -> QueryLockingState.Response:
        """Log the answer (a long joint name shortened) and return it."""
        shown = joint if len(joint) <= 40 else joint[:40] + '...'
        if answer.success:
            self.get_logger().info(f'{shown}: {"locked" if answer.locked else "unlocked"}')
        elif is_refused_query(joint):      # a client's handshake; rclpy: one call site, one severity
            self.get_logger().info(f'{shown!r}: no answer ({answer.message})')
        else:
            self.get_logger().warning(f'{shown!r}: no answer ({answer.message})')
        return answer

    def _check_request(self, joint: str) -> str | None:
        """Why a request cannot be answered before asking anybody, or None."""
        known = self._rules.known
        if known is None and self.backend == 'human':
            names, _ = self._configuration()
            checked = validate_joint_name(joint, None, 'joint')
            if isinstance(checked, Rejection):
                return checked.reason
            if not names:
                return (f'{NO_JOINT_STATES}: the configuration of {joint!r} is unknown until a joint state '
                        'arrives on the joint states topic')
            known = frozenset(names)
        checked = validate_joint_name(joint, known, 'joint')
        return checked.reason if isinstance(checked, Rejection) else None

    async def _ask_sim(self, joint: str) -> QueryLockingState.Response:
        timeout = float(self.get_parameter('timeout').value)
        deadline = time.monotonic() + timeout
        name = self._sim_name
        if not await self._waits.until(lambda: self._stopping or self._client.service_is_ready(), timeout) \
                or self._stopping:
            return _failure(f'{name} not available after {timeout:g} s')
        future = self._client.call_async(QueryLockingState.Request(joint=joint))
        await self._waits.until(lambda: self._stopping or future.done(), max(deadline - time.monotonic(), 0.0))
        result = future.result() if future.done() else None
        if result is None:
            self._client.remove_pending_request(future)
            future.cancel()
            return _failure('the oracle is shutting down' if self._stopping else
                            f'{name} did not answer within {timeout:g} s')
        if len(result.names) != len(result.positions):
            return _failure(f'{name} answered with {len(result.names)} names but {len(result.positions)} positions')
        if not all(math.isfinite(p) for p in result.positions):
            return _failure(f'{name} answered with a non-finite position')
        return result

    async def _ask_person(self, joint: str) -> QueryLockingState.Response:
        if self._terminal is None:
            return _failure('no terminal')
        if self._stopping:
            return _failure('interrupted at the terminal')
        names, positions = self._configuration()
        shown = ', '.join(f'{n}={p:.4f}' for n, p in zip(names, positions))
        locked = await self._terminal.ask(
            f"oracle: is joint '{joint}' locked? configuration: {shown}\n"
            "answer locked (l) or unlocked (u):",
            parse_locking_answer, "please answer exactly 'locked', 'l', 'unlocked' or 'u':")
        if locked is None:
            if not self._terminal.ended:
                return _failure('interrupted at the terminal')
            stop_at_end_of_input(self, self._terminal, 'questions can be answered')
            return _failure(END_OF_INPUT)
        names, positions = self._configuration()
        return QueryLockingState.Response(success=True, locked=locked, names=names, positions=positions,
                                          p_wrong=float(self.get_parameter('human_p_wrong').value))

    # --- shutdown --------------------------------------------------------------------------------
    async def stop(self) -> bool:
        """A stop signal: answer the pending requests with a failure (a question at the terminal is given up, a
        probe stops); whether one was pending (its answer is sent once this returns)."""
        self._stopping = True
        pending = self._pending > 0
        if self._terminal is not None:
            self._terminal.interrupt()
        await self._waits.until(lambda: self._pending == 0)
        return pending


def main(args: list[str] | None = None) -> int:
    """Run the oracle node until Ctrl-C; a pending request is answered `success: false`."""
    return spin_node('oracle_node', OracleNode, args, on_stop=OracleNode.stop)
