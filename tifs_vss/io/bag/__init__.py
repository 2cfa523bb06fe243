"""rosbag2-compatible MCAP bags without a ROS runtime (report Section VIII, data system): one module per job, and
the bag API exported here. The format, crash safety and the producers: docs/data.md."""

from ..definitions import BagError
from .reader import BagReader, TopicInfo, copy_bag
from .scanner import BagMessage, FileScan, RecoveryReport, recover, scan_file, summary_scan
from .series import ForeignTopics, Series, read_signals
from .writer import (
    COMPRESSIONS,
    DEFAULT_CHUNK_SIZE,
    DEFAULT_FLUSH_INTERVAL,
    SCHEMA_ENCODING,
    BagWriter,
    TopicStats,
    bag_information,
    write_metadata_yaml,
)

__all__ = [
    "COMPRESSIONS",
    "DEFAULT_CHUNK_SIZE",
    "DEFAULT_FLUSH_INTERVAL",
    "SCHEMA_ENCODING",
    "BagError",
    "BagMessage",
    "BagReader",
    "BagWriter",
    "FileScan",
    "ForeignTopics",
    "RecoveryReport",
    "Series",
    "TopicInfo",
    "TopicStats",
    "bag_information",
    "copy_bag",
    "read_signals",
    "recover",
    "scan_file",
    "summary_scan",
    "write_metadata_yaml",
]
