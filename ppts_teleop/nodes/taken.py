"""
Subscriptions that no executor serves: their owner takes the pending messages in batches.

An executor wakes its thread and runs a callback for every message; a node that needs its
messages only at its own pace (the recorder's take loop, the master's tick) makes its
subscriptions in a :class:`Taken` group, leaves them out of its ``subscriptions`` property
(:func:`served`: every executor, EventsExecutor included, then ignores them) and drains them with
:func:`take_all`. The reader's queue (the subscription's QoS depth) holds them meanwhile.
"""
from rclpy.callback_groups import CallbackGroup

__all__ = ['Taken', 'never_called', 'served', 'take_all']


class Taken(CallbackGroup):
    """Callback group the executor never runs: the owner takes these messages itself."""

    def can_execute(self, entity):
        """Never: the messages are taken in batches (:func:`take_all`)."""
        return False

    def beginning_execution(self, entity):
        """Never (see :meth:`can_execute`)."""
        return False

    def ending_execution(self, entity):
        """Nothing to release."""


def never_called(data):
    """Do nothing: the callback of a subscription in a :class:`Taken` group."""


def served(subscriptions, group):
    """Return ``subscriptions`` without those of ``group``: what the executor is to see."""
    return [sub for sub in subscriptions if sub.callback_group is not group]


def take_all(subscription, raw=True):
    """Take every pending message of ``subscription``: a list of (message, info dict)."""
    out = []
    handle, msg_type = subscription.handle, subscription.msg_type
    with handle:
        take = handle.take_message
        got = take(msg_type, raw)
        while got is not None:
            out.append(got)
            got = take(msg_type, raw)
    return out
