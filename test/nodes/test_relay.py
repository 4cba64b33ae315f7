"""
relay: 0.5 s added latency, never less, order, two types, refused values.

How much more than the delay a message takes depends on how busy the machine is (a benchmark
figure, ``make bench``): the tests check only what the mechanism guarantees. The relay releases a
message once its clock has passed arrival + delay, so the delay the test measures (receive time
minus send time, both after and before the relay's own two readings) is never below the delay,
when measured on the relay's clock: the ROS system time, CLOCK_REALTIME (``CLOCK``). (The
monotonic clock is not that clock: while the system clock is being slewed they differ in rate,
and a stress run measured a release 1.7 ms "early" on it.)
"""
import threading
import time

from builtin_interfaces.msg import Time as TimeMsg
from geometry_msgs.msg import PoseStamped, TwistStamped
from harness import config, NodeProcess, wait_for
import numpy as np
import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from ros_probe import Probe
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64, String

CLOCK = time.time   # the relay's clock: ROS system time (CLOCK_REALTIME)
ROUND = 1e-6        # s: float seconds near 1.8e9 s carry 2.4e-7 s of round-off (relay and test)


def _numbered(bucket, warm=('0', '')):
    """Return the received (time, message) pairs that are not warm-up messages."""
    return [(t, m) for t, m in list(bucket) if m.header.frame_id not in warm]


def _send_and_measure(probe, pubs, make, n, period=0.01):
    """Publish ``n`` messages per publisher at 1/period Hz; return their send times."""
    sent = []
    for k in range(n):
        t, start = CLOCK(), time.monotonic()
        for pub in pubs:
            pub.publish(make(pub, k))
        sent.append(t)
        time.sleep(max(0.0, period - (time.monotonic() - start)))
    return sent


@pytest.mark.ros
@pytest.mark.slow
def test_delays_two_message_types_by_half_a_second_in_order():
    with Probe() as probe, NodeProcess('relay', params_file=config('relay.yaml')) as relay:
        poses = probe.subscribe('delayed/command_pose', PoseStamped, stamp=CLOCK)
        twists = probe.subscribe('delayed/command_twist', TwistStamped, stamp=CLOCK)
        delays = probe.subscribe('relay/achieved_delay', Float64)
        pose_pub = probe.publisher('master/command_pose', PoseStamped)
        twist_pub = probe.publisher('master/command_twist', TwistStamped)
        assert wait_for(lambda: pose_pub.get_subscription_count() and
                        twist_pub.get_subscription_count() and
                        probe.node.count_publishers('delayed/command_twist'), 20.0), \
            relay.output()

        def make(pub, k):
            msg = PoseStamped() if pub is pose_pub else TwistStamped()
            msg.header.frame_id = str(k)                      # sequence number
            msg.header.stamp = probe.node.get_clock().now().to_msg()
            if pub is pose_pub:
                msg.pose.position.x = 0.001 * k
            else:
                msg.twist.linear.y = -0.001 * k
            return msg
        # warm-up until both paths deliver (the first samples after matching may be missed)
        assert wait_for(lambda: _send_and_measure(probe, [pose_pub, twist_pub], make, 1) and
                        probe.count('delayed/command_pose') and
                        probe.count('delayed/command_twist'), 20.0, interval=0.05)
        # (the warm-up messages, frame_id '0', may still be queued: the test's are numbered)
        n = 250                                                # 2.5 s at 100 Hz
        sent = _send_and_measure(probe, [pose_pub, twist_pub], lambda p, k: make(p, k + 1), n)
        for bucket in (poses, twists):
            assert wait_for(lambda: len(_numbered(bucket)) >= n, 30.0), relay.output()
        code = relay.interrupt()
    assert code == 0
    poses, twists = _numbered(poses), _numbered(twists)
    for bucket in (poses, twists):
        seq = [int(m.header.frame_id) - 1 for _, m in bucket]
        assert seq == list(range(n))                           # order kept, nothing lost
        achieved = np.array([t_rx for t_rx, _ in bucket]) - np.array(sent)
        # measured by the test itself on the relay's clock, receive minus send: never < 0.5 s
        assert np.all(achieved >= 0.5 - ROUND), np.percentile(achieved, [0, 50, 99])
    # payload untouched
    assert poses[-1][1].pose.position.x == pytest.approx(0.001 * n)
    assert twists[-1][1].twist.linear.y == pytest.approx(-0.001 * n)
    # the relay's own figure, release minus arrival on its one clock: never below 0.5 s
    reported = np.array([m.data for _, m in delays])
    assert reported.size > 0 and np.all(reported >= 0.5 - 1e-9), reported.min(initial=0.5)


@pytest.mark.ros
@pytest.mark.slow
def test_discovers_the_type_and_refuses_a_negative_delay_on_set():
    params = {'input_topics': ['chatter'], 'output_topics': ['chatter_late'], 'types': ['auto'],
              'delay': 0.2}
    with Probe() as probe, NodeProcess('relay', params=params) as relay:
        late = probe.subscribe('chatter_late', String, stamp=CLOCK)
        pub = probe.publisher('chatter', String)
        assert wait_for(lambda: pub.get_subscription_count() and
                        probe.node.count_publishers('chatter_late'), 20.0), relay.output()
        assert wait_for(lambda: _send_and_measure(probe, [pub], lambda p, k: String(data='w'), 1)
                        and probe.count('chatter_late'), 20.0, interval=0.05)
        sent = _send_and_measure(probe, [pub], lambda p, k: String(data=f'm{k}'), 50)

        def numbered():
            return [(t, m) for t, m in list(late) if m.data != 'w']
        assert wait_for(lambda: len(numbered()) >= 50, 30.0), relay.output()
        assert [m.data for _, m in numbered()] == [f'm{k}' for k in range(50)]
        achieved = np.array([t for t, _ in numbered()]) - np.array(sent)
        assert np.all(achieved >= 0.2 - ROUND), np.percentile(achieved, [0, 50, 99])

        client = probe.node.create_client(SetParameters, '/relay/set_parameters')
        assert client.wait_for_service(timeout_sec=20.0), relay.output()
        value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=-0.5)
        future = client.call_async(SetParameters.Request(
            parameters=[Parameter(name='delay', value=value)]))
        assert wait_for(future.done, 20.0), relay.output()
        result = future.result().results[0]
        assert not result.successful and 'delay' in result.reason
        assert relay.alive()
        code = relay.interrupt()
    assert code == 0


@pytest.mark.ros
@pytest.mark.parametrize('params, reason', [
    ({'delay': -0.5}, 'delay'),
    ({'input_topics': ['a', 'b'], 'output_topics': ['c']}, 'must have equal lengths'),
    ({'types': ['nope/msg/Missing', 'auto']}, 'unknown message type'),
    ({'input_topics': ['a'], 'output_topics': ['a']}, 'feed itself'),
])
def test_invalid_parameters_are_refused_with_a_reason(params, reason):
    relay = NodeProcess('relay', params=params)
    code = relay.wait(30.0)
    if code is None:
        relay.interrupt()
    assert code == 2, relay.output()
    assert reason in relay.output()


@pytest.mark.ros
@pytest.mark.slow
def test_delay_runs_on_simulated_time():
    """
    With use_sim_time the 0.5 s are simulated seconds, never fewer; order is kept.

    Simulated time runs at twice the wall speed here; the relay's own figure (release minus
    arrival, both on its simulated clock) is what is checked: wall times depend on the load.
    """
    with Probe() as probe, NodeProcess('relay', params_file=config('relay.yaml'),
                                       params={'use_sim_time': True}) as relay:
        clock_pub = probe.publisher('/clock', Clock)
        sim = {'t': 1000.0, 'run': True}

        def tick():                                   # simulated time at twice the wall speed,
            start, t0 = time.monotonic(), sim['t']    # a /clock message every ~1 ms
            while sim['run']:
                sim['t'] = t0 + 2.0 * (time.monotonic() - start)
                sec = int(sim['t'])
                clock_pub.publish(Clock(clock=TimeMsg(sec=sec,
                                                      nanosec=int((sim['t'] - sec) * 1e9))))
                time.sleep(0.001)
        thread = threading.Thread(target=tick, daemon=True)
        thread.start()
        try:
            late = probe.subscribe('delayed/command_pose', PoseStamped)
            delays = probe.subscribe('relay/achieved_delay', Float64)
            pub = probe.publisher('master/command_pose', PoseStamped)
            assert wait_for(lambda: pub.get_subscription_count() and
                            probe.node.count_publishers('delayed/command_pose'), 20.0), \
                relay.output()
            assert wait_for(lambda: _send_and_measure(probe, [pub], lambda p, k: PoseStamped(),
                                                      1) and probe.count('delayed/command_pose'),
                            20.0, interval=0.05)

            def make(p, k):
                msg = PoseStamped()
                msg.header.frame_id = str(k)
                return msg
            _send_and_measure(probe, [pub], make, 100)
            assert wait_for(lambda: len(_numbered(late, ('',))) >= 100, 30.0), relay.output()
        finally:
            sim['run'] = False
            thread.join(2.0)
        code = relay.interrupt()
    assert code == 0
    assert [m.header.frame_id for _, m in _numbered(late, ('',))] == [str(k) for k in range(100)]
    reported = np.array([m.data for _, m in delays])
    assert reported.size > 0 and np.all(reported >= 0.5 - 1e-9), reported.min(initial=0.5)
