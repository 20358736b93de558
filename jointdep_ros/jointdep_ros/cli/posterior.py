"""`jointdep posterior`: the dependency posterior of a world given an observation log (and segmentations)."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Mapping

from jointdep_core.belief import Belief
from jointdep_core.errors import JointdepError
from jointdep_core.observation_log import read_observation_log
from jointdep_core.segments_file import read_segmentations
from jointdep_core.world import load_world


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """--world, --observations, --segments, --no-cpd, --max-masters, --json."""
    parser.add_argument('--world', required=True, metavar='NAME|FILE', help='built-in world name or YAML file')
    parser.add_argument('--observations', required=True, metavar='LOG.jsonl', help='observation log (JSON lines)')
    parser.add_argument('--segments', metavar='SEG.json', help='border probabilities per joint (change points)')
    parser.add_argument('--no-cpd', action='store_true',
                        help='ignore change points: constant border probability (the paper baseline)')
    parser.add_argument('--max-masters', type=int, choices=(1, 2), default=2,
                        help="largest master set of a hypothesis: 1 = the paper's model, 2 = pairs too (default)")
    parser.add_argument('--json', action='store_true', help='print {"joints": {...}, "entropy_sum": ...}')


def posterior_json(posteriors: Mapping[str, Mapping[str, float]], entropy_sum: float) -> str:
    """The `--json` text: {"joints": {joint: {master candidate or "independent": p}}, "entropy_sum": nat}."""
    return json.dumps({'joints': posteriors, 'entropy_sum': entropy_sum})


def main(args: argparse.Namespace) -> int:
    """0 after printing the posterior; 1 when the world, log or segmentations cannot be used."""
    try:
        world = load_world(args.world)
        log = read_observation_log(args.observations)
        segmentations = read_segmentations(args.segments) if args.segments else None
        belief = Belief(world, segmentations=segmentations, use_changepoints=not args.no_cpd,
                        max_masters=args.max_masters)
    except JointdepError as exc:
        print(f'jointdep posterior: {exc}', file=sys.stderr)
        return 1
    logged = sorted({observation.joint for observation in log.observations})
    if logged and not set(logged) & set(world.names):
        print(f'jointdep posterior: world {world.name!r} ({", ".join(world.names)}) has none of the joints '
              f'{args.observations} observes ({", ".join(logged)}): the log is of another world', file=sys.stderr)
        return 1
    for problem in log.problems:
        print(f'jointdep posterior: skipped {problem}', file=sys.stderr)
    for observation in log.observations:
        try:
            belief.add(observation)
        except JointdepError as exc:
            print(f'jointdep posterior: skipped step {observation.step}: {exc}', file=sys.stderr)
    if args.json:
        print(posterior_json(belief.posteriors(), belief.entropy_sum()))
        return 0
    masters = "one master (the paper's model)" if args.max_masters == 1 else 'one or two masters'
    print(f'{world.name}: {len(belief.observations)} observations, '
          f'{"constant borders" if args.no_cpd or not args.segments else "change-point borders"}, {masters}')
    for joint, posterior in belief.posteriors().items():
        ranked = sorted(posterior.items(), key=lambda item: -item[1])
        shares = ', '.join(f'{name} {probability:.3f}' for name, probability in ranked)
        print(f'  {joint}: {shares}  (entropy {belief.entropy(joint):.3f} nat)')
    print(f'  entropy sum {belief.entropy_sum():.3f} nat')
    return 0
