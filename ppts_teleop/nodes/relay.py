"""
The communication channel: delay every message by ``delay`` seconds (paper: 0.5 s latency).

Each topic of ``input_topics`` is subscribed as serialized bytes (``raw=True``) and republished
unchanged on the matching ``output_topics`` entry ``delay`` seconds later, on the node's clock
(``use_sim_time`` works). Any message type: the types come from ``types`` (one per topic, or
``['auto']``) and ``auto`` entries are discovered from the graph (the relay waits until a publisher
of that topic appears). All topics share one :class:`ppts_teleop.core.delay_line.DelayLine`, so
order is preserved within and across topics; memory is bounded by ``max_queue`` (drop-oldest,
counted); ``jitter`` and ``loss`` (seeded) model a worse link.

Release timing: one timer, re-armed after every release to fire at the next item's due time
(period = max(``tick``, due - now)), and re-armed on arrival when the line was empty. The timer
thus wakes about once per message instead of every ``tick``; the release error is the
executor's wake-up latency, and ``tick`` (default 1 ms) bounds how often it can fire.

Measured delay: release - arrival on the node clock, published per released message on
``relay/achieved_delay`` (std_msgs/Float64, s; only while it has a subscriber: a publish costs
the thread about as much as the release it measures, docs/performance.md) and summarised
(p50/p99) on ``/diagnostics`` at 1 Hz; for types with a ``header`` (``measure_stamp``),
release - header.stamp is summarised there too. QoS: reliable, depth ``qos_depth``
(``reliable: false`` for best effort).
"""
from collections import deque
import importlib
import math

import numpy as np

from ppts_teleop.core.cdr_fields import header_stamp
from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.params.relay import LINK_FIELDS, SCHEMA
from ppts_teleop.core.relay_loop import IDLE_PERIOD, RelayLoop
from ppts_teleop.nodes.diagnostics import FrequencyStatus, OK, Updater, WARN
from ppts_teleop.nodes.log_throttle import LogThrottle
from ppts_teleop.nodes.params import declare_params
from ppts_teleop.nodes.runtime import exit_with, run_node

from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rclpy.time import Time
from std_msgs.msg import Float64

_NO_STAMP, _STAMP_FIRST, _STAMP_INSIDE = 0, 1, 2


def _stamp_kind(cls):
    """How to read header.stamp of ``cls``: not at all, from the bytes, or deserialized."""
    if not hasattr(cls, 'header'):
        return _NO_STAMP
    fields = list(cls.get_fields_and_field_types().items())
    return _STAMP_FIRST if fields[0] == ('header', 'std_msgs/Header') else _STAMP_INSIDE


def import_type(name):
    """Message class of ``pkg/msg/Type`` (or ``pkg/Type``); ConfigError when unknown."""
    parts = name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ConfigError(f'message type must look like pkg/msg/Type, got {name!r}')
    try:
        return getattr(importlib.import_module(f'{parts[0]}.{parts[1]}'), parts[2])
    except (ImportError, AttributeError):
        raise ConfigError(f'unknown message type {name!r}') from None


def _types(values):
    """Refuse a message type that cannot be imported (the schema checks the form only)."""
    for name in values['types']:
        if name in ('auto', ''):
            continue
        try:
            import_type(name)
        except ConfigError as exc:
            return str(exc)
    return None


class Relay(Node):
    """Serialized pass-through delay line for several topics."""

    def __init__(self):
        super().__init__('relay')
        self._log_types = LogThrottle(10.0)   # log_throttle.py
        config = declare_params(self, SCHEMA, on_change=self.on_parameters, extra_check=_types)
        self.link = RelayLoop(config)
        self.line = self.link.line
        self.tick = config.tick
        self.measure_stamp = config.measure_stamp
        self.qos = QoSProfile(depth=config.qos_depth,
                              reliability=ReliabilityPolicy.RELIABLE if config.reliable
                              else ReliabilityPolicy.BEST_EFFORT)
        inputs, outputs = list(config.input_topics), list(config.output_topics)
        types = list(config.types)
        if len(types) == 1:
            types = types * len(inputs)
        self.inputs = [self.resolve_topic_name(t) for t in inputs]
        self.outputs = list(outputs)
        self.type_names = [None if t in ('auto', '') else t for t in types]
        self.pubs = [None] * len(inputs)
        self.subs = [None] * len(inputs)
        self.msg_classes = [None] * len(inputs)
        self.stamped = [0] * len(inputs)   # release - header.stamp of topic i: STAMP_*
        self.received = [0] * len(inputs)
        self.released = [0] * len(inputs)
        self.stamp_delays = deque(maxlen=2000)
        self._delay_msg = Float64()            # reused: publish() serializes at once
        self._clock = self.get_clock()
        self.delay_pub = self.create_publisher(Float64, 'relay/achieved_delay', 100)
        self.release_timer = self.create_timer(IDLE_PERIOD, self.on_release)
        self.armed_at = None
        for i in range(len(inputs)):
            if self.type_names[i] is not None:
                self._connect(i, self.type_names[i])
        self.discovery_timer = None
        if not all(self.subs):
            self.discovery_timer = self.create_timer(0.25, self.on_discover)
        self.diagnostics = Updater(self, 1.0, hardware_id='relay')
        self.diagnostics.add('delay line', self.on_diagnostics)
        for i, topic in enumerate(self.inputs):
            self.diagnostics.add_frequency(FrequencyStatus(
                f'{topic} rate', *config.input_rate, count=lambda i=i: self.received[i]))
        self.get_logger().info(
            f'delaying {inputs} -> {outputs} by {config.delay} s '
            f'(jitter {config.jitter} s, loss {config.loss})')

    # ----------------------------------------------------------------------------- wiring
    def _connect(self, i, type_name):
        cls = import_type(type_name)
        self.msg_classes[i] = cls
        self.stamped[i] = _stamp_kind(cls) if self.measure_stamp else _NO_STAMP
        self.type_names[i] = type_name
        self.pubs[i] = self.create_publisher(cls, self.outputs[i], self.qos)
        self.subs[i] = self.create_subscription(
            cls, self.inputs[i], lambda data, i=i: self.on_message(i, data), self.qos, raw=True)
        self.get_logger().info(f'{self.inputs[i]} [{type_name}] -> {self.outputs[i]}')

    def on_discover(self):
        """Find the type of every ``auto`` topic once a publisher of it is in the graph."""
        known = dict(self.get_topic_names_and_types())
        for i, topic in enumerate(self.inputs):
            if self.subs[i] is not None or topic not in known:
                continue
            found = known[topic]
            if len(found) != 1:
                if self._log_types.due():
                    self.get_logger().error(f'{topic} has several types {found}: set types')
                continue
            self._connect(i, found[0])
        if all(self.subs):
            self.discovery_timer.cancel()

    def on_parameters(self, config, names):
        """Apply new delay, jitter or loss to the messages that arrive from now on."""
        changes = self.link.set_link({name: getattr(config, name) for name in LINK_FIELDS
                                      if name in names})
        if changes:
            self.get_logger().info(f'link now {changes}')

    # ----------------------------------------------------------------------------- data path
    def _now(self):
        return self._clock.now().nanoseconds * 1e-9

    def on_message(self, i, data):
        """Queue one serialized message; arm the release timer if it is the next due."""
        now = self._now()
        self.received[i] += 1
        if self.link.push(now, (i, data)):
            self._arm(now)

    def _arm(self, now):
        period = self.link.wait(now, self.tick)
        self.release_timer.timer_period_ns = math.ceil(period * 1e9)     # never early
        self.release_timer.reset()

    def on_release(self):
        """Publish every message that is due, in order, then re-arm for the next one."""
        now = self._now()
        pubs, released, stamped = self.pubs, self.released, self.stamped
        delay_msg, delay_pub = self._delay_msg, self.delay_pub
        for t_arrival, (i, data) in self.link.pop_due(now):
            pubs[i].publish(data)
            released[i] += 1
            if delay_pub.get_subscription_count():
                delay_msg.data = now - t_arrival
                delay_pub.publish(delay_msg)
            if stamped[i]:
                self._measure_stamp(i, data, now)
        self._arm(now)

    def _measure_stamp(self, i, data, now):
        stamp = header_stamp(data) if self.stamped[i] == _STAMP_FIRST else None
        if stamp is None:
            msg = deserialize_message(data, self.msg_classes[i])
            stamp = Time.from_msg(msg.header.stamp).nanoseconds * 1e-9
        if stamp > 0.0:
            self.stamp_delays.append(now - stamp)

    # ----------------------------------------------------------------------------- report
    def stats(self):
        """Delay line statistics plus per-topic counts and release - header.stamp p50/p99."""
        out = self.line.stats()
        stamp = np.array(self.stamp_delays)
        out['stamp_delay_p50_s'] = float(np.percentile(stamp, 50)) if stamp.size else math.nan
        out['stamp_delay_p99_s'] = float(np.percentile(stamp, 99)) if stamp.size else math.nan
        out.update(self.link.clock.counts(), clock_jump_drops=self.link.clock_jump_drops)
        for i, topic in enumerate(self.inputs):
            out[f'received[{topic}]'] = self.received[i]
            out[f'released[{topic}]'] = self.released[i]
        return out

    def on_diagnostics(self, status):
        """Report achieved-delay p50/p99, counts and drops."""
        waiting = [t for t, s in zip(self.inputs, self.subs) if s is None]
        status.summary(WARN if waiting or self.line.overflow else OK,
                       f'waiting for publishers of {waiting}' if waiting
                       else f'delay {self.line.config.delay} s')
        for key, value in self.stats().items():
            status.add(key, f'{value:.6f}' if isinstance(value, float) else value)


def main(args=None):
    """Run the relay node (``ros2 run ppts_teleop relay``)."""
    exit_with(run_node(Relay, args))


__all__ = ['Relay', 'SCHEMA', 'import_type', 'main']
