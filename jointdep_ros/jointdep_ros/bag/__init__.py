"""Bag tools: record topics to, play them from and summarize standard rosbag2 bags (MCAP, version 9)."""

from .errors import BagError
from .info import BagSummary, TopicSummary, format_summary, summarize
from .player import BagPlayer, PlayedMessage, PlayStats, parse_remap
from .reader import BagMessage, BagReader, BagTopic
from .recorder import BagRecorder

__all__ = [
    'BagError', 'BagMessage', 'BagPlayer', 'BagReader', 'BagRecorder', 'BagSummary', 'BagTopic',
    'PlayStats', 'PlayedMessage', 'TopicSummary', 'format_summary', 'parse_remap', 'summarize',
]
