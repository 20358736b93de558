"""`jointdep replay BAG`: re-run the inference of a recorded bag from its sensor data and observations alone."""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import tempfile
from pathlib import Path

# Domain ids the replay picks from for its private graph: above the 1..100 the tests and demos use.
PRIVATE_DOMAINS = range(101, 233)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The bag, the outputs and the playback settings."""
    from jointdep_ros.replay import DEFAULT_RATE

    parser.add_argument('bag', type=Path, help='bag directory (or .mcap/.db3 file) with /joint_states (the '
                                               'wrench rides on its effort) and /jointdep/observations '
                                               '(stored with or without the leading /)')
    parser.add_argument('--json', type=Path, metavar='OUT',
                        help='write the belief reached in the format of `jointdep posterior --json`')
    parser.add_argument('--segments', type=Path, metavar='SEG.json',
                        help='write the segmentations the new cpd_node learned (`jointdep posterior --segments`)')
    parser.add_argument('--rate', type=float, default=DEFAULT_RATE,
                        help=f'playback speed factor (default {DEFAULT_RATE:g}: as fast as cpd_node keeps up)')
    parser.add_argument('--world', metavar='NAME|FILE',
                        help='world of the bag (default: the one stored in its metadata); built-in name, YAML '
                             'file or random_SEED')
    parser.add_argument('--no-cpd', action='store_true',
                        help='no cpd_node: belief_node on the constant border baseline (for bags of --no-cpd runs)')
    parser.add_argument('--run-dir', type=Path,
                        help='folder for world.yaml, node logs and the new observation log (default: temporary)')
    parser.add_argument('--domain-id', type=int, metavar='N',
                        help='ROS domain of the replayed nodes (default: a random private one in 101-232, so a '
                             'running graph is not disturbed)')
    parser.add_argument('--timeout', type=float, metavar='S',
                        help='seconds before the replay is given up (default: bag duration / rate + 120)')


def main(args: argparse.Namespace) -> int:
    """0 after printing the belief reached; 1 when the bag, the world or a node fails."""
    from jointdep_core.errors import JointdepError
    from jointdep_ros.bag.errors import BagError

    try:
        return _replay(args)
    except (BagError, JointdepError) as exc:
        print(f'jointdep replay: {exc}', file=sys.stderr, flush=True)
        return 1


def _replay(args: argparse.Namespace) -> int:
    from jointdep_core.segments_file import write_segmentations
    from jointdep_ros.cli.belief import belief_table
    from jointdep_core.world import resolve_world
    from jointdep_ros.cli.posterior import posterior_json
    from jointdep_node.domains import claim_domain
    from jointdep_ros.replay import Replay, ReplayError, describe

    if args.domain_id is not None and not 0 <= args.domain_id <= 232:
        raise ReplayError(f'--domain-id must be in 0..232, got {args.domain_id}')
    if args.domain_id is not None:
        domain = args.domain_id
    else:                   # held until this process ends: no other replay or test suite takes the same id
        try:
            domain, _lock = claim_domain(PRIVATE_DOMAINS)
        except RuntimeError as exc:
            raise ReplayError(f'{exc}: choose one with --domain-id') from exc
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    world = resolve_world(args.world) if args.world is not None else None
    with contextlib.ExitStack() as stack:
        run_dir = args.run_dir or Path(stack.enter_context(tempfile.TemporaryDirectory(prefix='jointdep-replay-')))
        replay = Replay(args.bag, run_dir=run_dir, world=world, rate=args.rate, use_changepoints=not args.no_cpd,
                        timeout=args.timeout)
        for disagreement in replay.bag.disagreements:
            print(f'jointdep replay: warning: {args.bag}: {disagreement}; replaying what is stored',
                  file=sys.stderr, flush=True)
        print(f'replaying {args.bag} ({replay.world.name}: {", ".join(replay.topics)}; '
              f'{replay.observation_count} observations) into new '
              f'{"belief_node" if args.no_cpd else "cpd_node and belief_node"} at rate {args.rate:g} on ROS '
              f'domain {domain}' + (f'; node logs in {run_dir}' if args.run_dir is not None else ''), flush=True)
        result = replay.run(progress=lambda line: print(line, flush=True))
    for warning in result.warnings:
        print(f'jointdep replay: warning: {warning}', file=sys.stderr, flush=True)
    print(belief_table(result.belief), flush=True)
    for line in describe(result):
        print(line, flush=True)
    if args.json is not None:
        try:
            args.json.write_text(posterior_json(result.posteriors, result.belief.entropy_sum) + '\n',
                                 encoding='utf-8')
        except OSError as exc:
            raise ReplayError(f'{args.json}: cannot write the belief: {exc}') from exc
        print(f'wrote {args.json}', flush=True)
    if args.segments is not None:
        write_segmentations(args.segments, result.segments)
        print(f'wrote {args.segments}', flush=True)
    return 0
