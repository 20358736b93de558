"""Bag tools: record (MCAP, version 9), play, summarize and verify rosbag2 bags, ours or `ros2 bag record`'s."""

from .compare import Disagreement, Subject
from .errors import BagError
from .info import BagSummary, TopicSummary, format_summary, summarize
from .metadata import BagMetadata
from .player import BagPlayer, PlayedMessage, PlayStats, parse_remap
from .reader import BagMessage, BagReader, BagTopic
from .recorder import BagRecorder
from .verify import Verification, format_verification, verify

__all__ = [
    'BagError', 'BagMessage', 'BagMetadata', 'BagPlayer', 'BagReader', 'BagRecorder', 'BagSummary', 'BagTopic',
    'Disagreement', 'PlayStats', 'PlayedMessage', 'Subject', 'TopicSummary', 'Verification', 'format_summary',
    'format_verification', 'parse_remap', 'summarize', 'verify',
]
