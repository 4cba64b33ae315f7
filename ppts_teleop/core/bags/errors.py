"""Errors of the bag package: each names the file and the problem in its message."""
from ppts_teleop.core.errors import DomainError

__all__ = ['BagError', 'MissingMetadata', 'UnknownMessageType', 'CorruptBag', 'CountMismatch',
           'UnsupportedBag']


class BagError(DomainError):
    """A bag cannot be used; the message names the file and the problem."""


class MissingMetadata(BagError):
    """A bag folder has no ``metadata.yaml`` (or the bag path does not exist)."""


class UnknownMessageType(BagError):
    """A topic's message type is malformed or cannot be resolved here."""


class CorruptBag(BagError):
    """A storage or metadata file is empty, truncated or unreadable."""


class CountMismatch(BagError):
    """The message counts the metadata announces differ from what was read."""


class UnsupportedBag(BagError):
    """A bag in a format this package does not play (ROS 1 bag, non-CDR serialization)."""
