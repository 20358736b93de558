"""`jointdep explore`: run fake_pr2, cpd_node, belief_node, oracle_node and maxce_node, show and record the run.

With `--robot pr2` fake_pr2 simulates the whole PR2 holding the furniture, and proprioception_node
and arm_mover join the graph (jointdep_ros.robots holds the wiring).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
import uuid
from pathlib import Path
from typing import Any

from jointdep_ros.cli.namespace import add_namespace_argument
from jointdep_ros.robots import Robot

SIM_PACKAGE = 'jointdep_sim'
ROS_PACKAGE = 'jointdep_ros'


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The run's world, strategy, budget and outputs."""
    parser.add_argument('--world', required=True,
                        help='built-in world, world YAML file, or random_SEED (three Tab. II objects)')
    parser.add_argument('--robot', type=Robot, choices=list(Robot), default=Robot.GRIPPER,
                        help='gripper: the floating gripper moves the furniture (default); pr2: the whole simulated '
                             'PR2 holds it, felt through its joints (proprioception_node) and moved by its arm '
                             '(arm_mover)')
    parser.add_argument('--strategy', choices=('maxce', 'entropy', 'random', 'maxce-plan'), default='maxce',
                        help="maxce: the paper's one-step MaxCE (default); entropy: minimum expected entropy; random; "
                             'maxce-plan: MaxCE over short plans of motions (docs/extensions.md)')
    parser.add_argument('--objective', choices=('kl', 'cross_entropy'), default='kl',
                        help='MaxCE objective: expected KL (default) or the literal cross-entropy of eq. 1')
    parser.add_argument('--no-cpd', action='store_true',
                        help='no change-point detection: constant segment-border probability (the baseline)')
    parser.add_argument('--actions', type=int, default=30, help='exploration steps (default 30)')
    parser.add_argument('--seed', type=int, default=0, help='seed of the strategy (default 0)')
    parser.add_argument('--candidates', type=int, default=4000, help='candidates scored per step (default 4000)')
    parser.add_argument('--oracle', choices=('sim', 'human', 'probe'), default='sim',
                        help='who answers the locking state: the simulator, you at this terminal, or the robot '
                             'by touch (probe: a small force-limited push of the joint)')
    parser.add_argument('--json', type=Path, metavar='OUT', help='write the run record as JSON')
    parser.add_argument('--plot', type=Path, metavar='OUT.png', help="draw the paper's Fig. 6")
    parser.add_argument('--log', type=Path, metavar='OUT.jsonl',
                        help='observation log (default: a new observations-<time>.jsonl in the run folder)')
    parser.add_argument('--run-dir', type=Path, help='folder for node logs and the world file (default: a new '
                                                     'temporary folder)')
    parser.add_argument('--timeout', type=float, default=900.0, help='seconds before the run is given up')
    parser.add_argument('--rate', type=float, default=1.0,
                        help='simulated seconds per wall second (default 1: real time); every node runs on /clock')
    add_namespace_argument(parser, 'the whole graph')
    parser.add_argument('--respawn', type=int, nargs='?', const=3, default=0, metavar='N',
                        help='restart a node that dies, up to N times per node (default without the flag: 0, the '
                             'run fails; --respawn alone: 3)')
    parser.add_argument('--attach', action='store_true',
                        help='do not start fake_pr2: use the robot side already running (fake_pr2 started on the '
                             "robot's host, or the real robot's drivers; docs/two-hosts.md)")
    parser.add_argument('--max-masters', type=int, choices=(1, 2), default=2,
                        help="largest master set of a hypothesis: 1 = the paper's model, 2 = pairs too (default)")
    parser.add_argument('--resume', action='store_true',
                        help='continue the exploration of --log, or of the newest log in --run-dir, after its last '
                             'step (no new sweep); refused for a log written for another world')


def _new_exploration_id() -> str:
    """A fresh exploration id that no YAML reader takes for a number (a bare hex id such as 907258334e52 is a
    float to rcl, and launch files pass parameters through YAML unquoted)."""
    return f'x{uuid.uuid4().hex[:12]}'


def _exploration_id(log: Path) -> str:
    """The id of the exploration `log` holds (its last observation's), for --resume; a new one if it has none."""
    from jointdep_core.observation_log import read_observation_log

    ids = [o.exploration for o in read_observation_log(log).observations if o.exploration]
    return ids[-1] if ids else _new_exploration_id()


def _choose_log(args: argparse.Namespace, world: Any, run_dir: Path) -> Path:
    """The run's observation log (a new one unless --resume); ObservationLogError says why none fits.

    A resumed log must have been written for this world (its name and digest, or for an old log its joint names).
    """
    from jointdep_core.observation_log import LogWorld, LogWorldError, check_log_world, read_log_world
    from jointdep_core.run_logs import choose_log

    log = choose_log(args.log, resume=args.resume, folder=run_dir)
    if args.resume:
        try:
            check_log_world(log, LogWorld.of(world))
        except LogWorldError as exc:
            found = read_log_world(log)
            own = f'its world (--world {found.name}, the same version)' if found is not None else 'its world'
            raise LogWorldError(f'--resume: {exc}; to continue it give {own}; for a new exploration give another '
                                '--log (or none) and leave out --resume') from exc
    return log.resolve()


def _rtf_line(record: dict[str, Any], asked: float) -> str:
    """The simulated seconds per wall second the run reached, next to the --rate asked for."""
    reached = record['final']['real_time_factor']
    text = f'{reached:.2f}' if reached is not None else 'not measured (fewer than two observations received)'
    return f'real-time factor reached: {text} (asked {asked:g})'


def _write_failed(path: Path | None, exploration: Any, error: str, started: float) -> None:
    """The record of a run that ended in an error: what was seen up to then, marked with the error."""
    if path is None:
        return
    try:
        record = exploration.partial_record()
        record['error'] = error
        record['status'] = 'failed'
        record['wall_time_s'] = time.monotonic() - started
        path.write_text(json.dumps(record, indent=1) + '\n', encoding='utf-8')
        print(f'wrote {path} (marked as failed)', file=sys.stderr)
    except OSError as exc:
        print(f'jointdep explore: cannot write {path}: {exc}', file=sys.stderr)


def main(args: argparse.Namespace) -> int:
    """0 when the exploration ran to the end, 1 when it failed, 130 on Ctrl-C."""
    from jointdep_core.errors import JointdepError
    from jointdep_core.observation_log import ObservationLogError
    from jointdep_core.world import resolve_world
    from jointdep_node.interrupts import held
    from jointdep_ros.explore_run import Exploration, ExploreSettings

    if args.respawn < 0:
        print('jointdep explore: --respawn N needs N >= 0', file=sys.stderr)
        return 2
    if args.actions < 1 or args.candidates < 1 or args.timeout <= 0 or not args.rate > 0:
        print('jointdep explore: --actions and --candidates must be >= 1, --timeout and --rate > 0', file=sys.stderr)
        return 2
    if args.resume and args.log is None and args.run_dir is None:
        print('jointdep explore: --resume: name the log to continue with --log, or the --run-dir of its run',
              file=sys.stderr)
        return 2
    try:
        world = resolve_world(args.world)
    except JointdepError as exc:
        print(f'jointdep explore: {exc}', file=sys.stderr)
        return 2
    run_dir = args.run_dir or Path(tempfile.mkdtemp(prefix='jointdep-explore-'))
    run_dir.mkdir(parents=True, exist_ok=True)
    try:
        log = _choose_log(args, world, run_dir)
    except ObservationLogError as exc:
        print(f'jointdep explore: {exc}', file=sys.stderr)
        if args.run_dir is None:
            run_dir.rmdir()
        return 2
    settings = ExploreSettings(strategy=args.strategy, objective=args.objective, use_changepoints=not args.no_cpd,
                               actions=args.actions, seed=args.seed, candidates=args.candidates,
                               oracle=args.oracle, log=log,
                               run_dir=run_dir.resolve(), timeout=args.timeout, rate=args.rate,
                               namespace=args.namespace, respawn=args.respawn, resume=args.resume, robot=args.robot,
                               max_masters=args.max_masters, attach=args.attach,
                               exploration=_exploration_id(log) if args.resume else _new_exploration_id())
    print(f'exploring {world.name} ({", ".join(world.names)}) with {args.strategy}'
          f'{" on the whole PR2" if args.robot is Robot.PR2 else ""}'
          f'{"" if settings.use_changepoints else " without change points"}, {args.actions} actions, seed '
          f'{args.seed}, {args.rate:g} x real time; node logs in {run_dir}', flush=True)
    exploration = Exploration(world, settings, out=sys.stdout)
    started = time.monotonic()
    try:
        record = exploration.run()
    except (KeyboardInterrupt, JointdepError) as exc:
        interrupted = isinstance(exc, KeyboardInterrupt)
        with held():        # Ctrl-C pressed again: after the nodes are stopped
            print('\ninterrupted: stopping the nodes' if interrupted else f'jointdep explore: {exc}',
                  file=sys.stderr)
            _write_failed(args.json, exploration, 'interrupted' if interrupted else str(exc), started)
            exploration.stop()
        return 130 if interrupted else 1
    exploration.stop()
    record['final']['wall_time_s'] = time.monotonic() - started
    record['status'] = 'completed'
    record['error'] = None
    print(exploration.structure_table(record))
    print(_rtf_line(record, args.rate))
    print(f'observations in {settings.log} (--resume --log {settings.log} continues them)')
    try:
        if args.json is not None:
            args.json.write_text(json.dumps(record, indent=1) + '\n', encoding='utf-8')
            print(f'wrote {args.json}')
        if args.plot is not None:
            from jointdep_ros.exploration_plot import plot_fig6
            plot_fig6(record, args.plot)
            print(f'wrote {args.plot}')
    except (OSError, JointdepError) as exc:
        print(f'jointdep explore: {exc}', file=sys.stderr)
        return 1
    return 0
