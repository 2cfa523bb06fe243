"""rosbag2-compatible MCAP bags, written and read without a ROS runtime (report Section VIII, data system).

A bag is a directory, as rosbag2 makes it (``metadata.yaml`` and one MCAP file per split, profile ``ros2``,
ros2msg schemas, CDR payloads), so ``ros2 bag info``, ``ros2 bag play``, the Foxglove app and the ``rosbags``
library open it. One module per job: the writer, the raw scanner with recovery, the reader, the signal series
and the column decoder of the reduction; the message definitions and the CDR codec they share with the Zenoh
links and the nodes are :mod:`tifs_vss.io.definitions` and :mod:`tifs_vss.io.cdr`. This package exports the
bag API. Design notes (the format record by record, crash safety, the producers): docs/data.md.
"""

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
