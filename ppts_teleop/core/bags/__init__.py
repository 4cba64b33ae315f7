"""
rosbag2 bags (MCAP or sqlite3) read, checked and written with the rosbags library; no rclpy.

Messages stay serialized (CDR bytes) end to end, so any message type passes through.
Timestamps are integers in nanoseconds. Every expected problem raises a :class:`BagError`
(a ``ValueError``) whose message names the file and the problem.
"""
from ppts_teleop.core.bags.errors import (BagError, CorruptBag, CountMismatch, MissingMetadata,
                                          UnknownMessageType, UnsupportedBag)
from ppts_teleop.core.bags.metadata import (FileEntry, metadata_dict, METADATA_VERSION,
                                            TopicEntry, upgrade_metadata, VERSIONS,
                                            write_metadata)
from ppts_teleop.core.bags.msgtypes import (is_valid_type_name, jazzy_typestore,
                                            normalize_type_name, register_msg_type)
from ppts_teleop.core.bags.qos import (encode_qos, INFINITE_TIME, make_qos, qos_from_yaml,
                                       qos_to_yaml)
from ppts_teleop.core.bags.reader import BagMessage, BagReader, ReadSummary, STORAGES, TopicInfo
from ppts_teleop.core.bags.writer import BagWriter, COMPRESSION_MODES

__all__ = [
    'BagError', 'MissingMetadata', 'UnknownMessageType', 'CorruptBag', 'CountMismatch',
    'UnsupportedBag', 'STORAGES', 'METADATA_VERSION', 'VERSIONS', 'INFINITE_TIME',
    'COMPRESSION_MODES', 'BagMessage', 'TopicInfo', 'ReadSummary', 'BagReader', 'BagWriter',
    'TopicEntry', 'FileEntry', 'metadata_dict', 'write_metadata', 'upgrade_metadata',
    'make_qos', 'encode_qos', 'qos_to_yaml', 'qos_from_yaml', 'jazzy_typestore',
    'register_msg_type', 'is_valid_type_name', 'normalize_type_name',
]
