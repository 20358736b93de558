"""`jointdep bag record|play|info`: what `ros2 bag` does, on machines without ros2cli.

Bags are standard rosbag2 (MCAP, metadata version 9), so `ros2 bag play` plays ours and
`jointdep bag play` plays theirs (sqlite3 or MCAP, metadata versions 1-9, split or not). What the
storage files hold decides; where metadata.yaml disagrees, both values are reported once.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
import time
from pathlib import Path

from jointdep_ros.bag.errors import BagError
from jointdep_ros.cli.namespace import add_namespace_argument

# [s] how long `play` waits, before it exits, for reliable subscribers to acknowledge what it played
ACK_TIMEOUT = 10.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the subcommands record, play and info."""
    sub = parser.add_subparsers(dest='command', required=True, metavar='{record,play,info}')

    record = sub.add_parser('record', help='record topics into a new MCAP bag',
                            description='Record topics (raw, with their publishers\' QoS) into a new bag '
                                        'directory; Ctrl-C or SIGTERM finishes the bag.')
    record.add_argument('output', type=Path, help='bag directory to create (must not exist)')
    which = record.add_mutually_exclusive_group(required=True)
    which.add_argument('--topics', nargs='+', metavar='T', help='topics to record (subscribed once they appear)')
    which.add_argument('--all', action='store_true',
                       help='record every topic that appears, except hidden ones, /rosout and /parameter_events')
    record.add_argument('--duration', type=float, metavar='S', help='stop after S seconds')
    record.add_argument('--zstd', action='store_true',
                        help='zstd-compress the MCAP chunks (any MCAP reader and `ros2 bag play` read them)')
    record.add_argument('--custom-data', nargs='+', default=[], metavar='KEY=VALUE',
                        help="store KEY=VALUE in metadata.yaml under custom_data (as `ros2 bag record` does)")

    play = sub.add_parser('play', help='publish the messages of a bag with their recorded timing',
                          description='Play a bag directory (or a .mcap/.db3 storage file).')
    play.add_argument('bag', type=Path, help='bag directory or storage file')
    play.add_argument('--rate', type=float, default=1.0, metavar='R', help='speed factor (default 1)')
    play.add_argument('--loop', action='store_true', help='play again and again until interrupted')
    play.add_argument('--topics', nargs='+', default=[], metavar='T',
                      help='play only these recorded topics (as the bag stores them, with or without the leading /)')
    play.add_argument('--remap', nargs='+', default=[], metavar='FROM:=TO',
                      help='publish recorded topic FROM on TO (then under --namespace, if given)')
    # Not ROS_NAMESPACE: a bag stores full names, so a graph's own bag would land in NS/NS/...
    add_namespace_argument(play, 'every played topic and /clock (/chatter is played on NS/chatter)',
                           from_environment=False)
    play.add_argument('--start-offset', type=float, default=0.0, metavar='S',
                      help='start S seconds after the first stored message')
    play.add_argument('--clock', type=float, nargs='?', const=40.0, default=0.0, metavar='HZ',
                      help='publish the bag time on /clock (rosgraph_msgs/Clock) at HZ (default 40)')
    play.add_argument('--wait-subscribers', type=float, default=0.0, metavar='S',
                      help='first wait up to S seconds until every played topic has a subscriber')

    info = sub.add_parser('info', help='summarize a bag: duration, topics, counts, rates',
                          description='Summarize a bag from its stored messages; list where metadata.yaml '
                                      'disagrees. Exit status 1 when the bag is damaged.')
    info.add_argument('bag', type=Path, help='bag directory or storage file')
    info.add_argument('--verify', action='store_true',
                      help='also check every storage file to its end and say whether the bag is complete '
                           '(exit status 1 when it is not)')


def _stop_event() -> threading.Event:
    """An event set by SIGINT or SIGTERM, so both finish cleanly instead of killing the process."""
    event = threading.Event()

    def handler(_signum: int, _frame: object) -> None:
        event.set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, handler)
    return event


def _custom_data(items: list[str]) -> dict[str, str]:
    """KEY=VALUE arguments as a mapping."""
    data: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition('=')
        if not sep or not key:
            raise BagError(f'record: --custom-data {item!r}: expected KEY=VALUE')
        data[key] = value
    return data


def _record(args: argparse.Namespace) -> int:
    from jointdep_node.context import PrivateNode
    from jointdep_ros.bag.recorder import BagRecorder

    if args.duration is not None and not args.duration > 0:
        raise BagError(f'record: --duration must be > 0 s, got {args.duration}')
    custom_data = _custom_data(args.custom_data)
    stop = _stop_event()
    own = PrivateNode('jointdep_bag_recorder', enable_rosout=False, start_parameter_services=False)
    node = own.node
    recorder = None
    try:
        print(f'recording to {args.output}; Ctrl-C to stop', flush=True)
        recorder = BagRecorder(
            node, args.output, topics=args.topics or (), all_topics=args.all, compress=args.zstd,
            custom_data=custom_data,
            on_subscribe=lambda topic, msgtype: print(f'recording {topic} ({msgtype})', flush=True),
            on_skip=lambda topic, why: print(f'jointdep bag record: not recording {topic}: {why}',
                                             file=sys.stderr, flush=True))
        deadline = time.monotonic() + args.duration if args.duration is not None else float('inf')
        while not stop.is_set() and time.monotonic() < deadline:
            own.executor.spin_once(timeout_sec=min(0.1, max(0.0, deadline - time.monotonic())))
    finally:
        if recorder is not None:
            recorder.close()
        own.close()
    counts = ', '.join(f'{topic}: {count}' for topic, count in sorted(recorder.counts.items()))
    print(f'wrote {args.output}: {recorder.message_count} messages ({counts or "no topics"})', flush=True)
    return 0


def _play(args: argparse.Namespace) -> int:
    from jointdep_node.context import PrivateNode
    from jointdep_ros.bag.player import BagPlayer, PlayedMessage, parse_remap
    from jointdep_ros.bag.progress import PlayProgress

    remaps = dict(parse_remap(text) for text in args.remap)
    stop = _stop_event()
    own = PrivateNode('jointdep_bag_player', enable_rosout=False, start_parameter_services=False)
    node = own.node
    try:
        player = BagPlayer(node, args.bag, rate=args.rate, loop=args.loop, topics=args.topics, remaps=remaps,
                           namespace=args.namespace, start_offset=args.start_offset, clock_hz=args.clock)
        try:
            for disagreement in player.bag.disagreements:
                print(f'jointdep bag play: warning: {args.bag}: {disagreement}; playing what is stored',
                      file=sys.stderr, flush=True)
            if args.wait_subscribers > 0 and not player.wait_for_subscribers(timeout=args.wait_subscribers,
                                                                              should_stop=stop.is_set):
                missing = [player.outputs[t] for t, p in player.publishers.items() if p.get_subscription_count() == 0]
                print(f'jointdep bag play: no subscriber after {args.wait_subscribers} s on '
                      f'{", ".join(missing)}; playing anyway', file=sys.stderr, flush=True)
            where = f' in namespace {args.namespace}' if args.namespace else ''
            print(f'playing {args.bag} ({player.bag.message_count} messages) at rate {args.rate}{where}', flush=True)
            played = 0
            progress = PlayProgress(player.start_ns, player.bag.end_ns, lambda line: print(line, flush=True))

            def count(message: PlayedMessage) -> None:
                nonlocal played
                played += 1
                progress(message)

            try:
                stats = player.play(should_stop=stop.is_set, on_message=count)
            except BagError:
                print(f'jointdep bag play: played the {played} messages before the damage', file=sys.stderr,
                      flush=True)
                raise
            finally:
                if not player.wait_for_acknowledgements(timeout=ACK_TIMEOUT):
                    print(f'not every reliable subscriber acknowledged every message within {ACK_TIMEOUT:g} s: '
                          'the last messages may not have arrived', file=sys.stderr, flush=True)
        finally:
            player.close()
    finally:
        own.close()
    print(f'played {stats.published} messages in {stats.passes} pass(es); lateness mean '
          f'{stats.mean_lateness * 1e3:.2f} ms, max {stats.max_lateness * 1e3:.2f} ms'
          + (' (stopped)' if stats.stopped else ''), flush=True)
    return 0


def _info(args: argparse.Namespace) -> int:
    from jointdep_ros.bag.info import format_summary, summarize
    from jointdep_ros.bag.verify import format_verification, verify

    summary = summarize(args.bag)
    if not args.verify:
        print(format_summary(summary), flush=True)
        return 1 if summary.problem else 0
    result = verify(args.bag)
    print(format_summary(summary, findings=False), flush=True)
    print(format_verification(result), flush=True)
    return 0 if result.complete else 1


def main(args: argparse.Namespace) -> int:
    """Run the subcommand; a bag problem is one line on stderr and exit status 1."""
    run = {'record': _record, 'play': _play, 'info': _info}[args.command]
    try:
        return run(args)
    except BagError as exc:
        print(f'jointdep bag {args.command}: {exc}', file=sys.stderr, flush=True)
        return 1
