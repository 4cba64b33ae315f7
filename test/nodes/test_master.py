"""master: fuses both hands, carries on with one, stops with none, survives NaN, exits cleanly."""
import math
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped, TwistStamped
from harness import config, NodeProcess, wait_for
import numpy as np
import pytest
from ros_probe import Probe

RADIUS = 0.09


def stamp(msg):
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def master_diagnostics(bucket):
    for _, msg in reversed(list(bucket)):
        for status in msg.status:
            if status.hardware_id == 'master':
                return status.level, {kv.key: kv.value for kv in status.values}
    return None, {}


def _settled(probe, topic, quiet, timeout):
    """Wait (up to ``timeout`` s) until nothing arrived on ``topic`` for ``quiet`` s."""
    last = [probe.count(topic), time.monotonic()]

    def quiet_now():
        count = probe.count(topic)
        if count != last[0]:
            last[:] = [count, time.monotonic()]
        return time.monotonic() - last[1] >= quiet
    return wait_for(quiet_now, timeout)


class Hands:
    """
    Test-side hands: a thread publishing a circle on haptic/<side>/pose at 200 Hz.

    ``sides`` says which hands publish, ``value`` overrides the (x, y) sent; the stamps come
    from the probe's clock.
    """

    def __init__(self, probe):
        self.probe = probe
        self.pubs = {side: probe.publisher(f'haptic/{side}/pose', PoseStamped, sensor=True)
                     for side in ('left', 'right')}
        self.sides = ()
        self.value = None
        self._running = True
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def _loop(self):
        while self._running:
            now = self.probe.node.get_clock().now()
            t = now.nanoseconds * 1e-9
            value = self.value
            for side in self.sides:
                msg = PoseStamped()
                msg.header.stamp = now.to_msg()
                msg.header.frame_id = f'haptic_{side}'
                x, y = value if value is not None else (RADIUS * math.cos(t), RADIUS * math.sin(t))
                msg.pose.position.x, msg.pose.position.y = x, y
                msg.pose.orientation.w = 1.0
                self.pubs[side].publish(msg)
            time.sleep(0.005)

    def close(self):
        self._running = False
        self._thread.join(2.0)


# s: the test's own hands are a Python thread beside the probe's spin thread; a 0.25 s stall of
# that thread on a loaded machine dropped both hands at once (a stress run). 1 s of silence is
# what the test makes on purpose; a stall that long is not.
HAND_TIMEOUT = 1.0


@pytest.mark.ros
@pytest.mark.slow
def test_one_hand_carries_on_both_silent_stops_and_nan_is_counted(request):
    with Probe() as probe, NodeProcess('master', params_file=config('master.yaml'),
                                       params={'hand_timeout': HAND_TIMEOUT}) as master:
        poses = probe.subscribe('master/command_pose', PoseStamped)
        twists = probe.subscribe('master/command_twist', TwistStamped)
        diags = probe.subscribe('/diagnostics', DiagnosticArray)
        hands = Hands(probe)
        request.addfinalizer(hands.close)
        assert wait_for(lambda: all(p.get_subscription_count() for p in hands.pubs.values()),
                        20.0), master.output()
        # matched, nothing sent yet: both hands waiting, not silent and not dropped
        assert wait_for(lambda: master_diagnostics(diags)[0] is not None, 20.0)
        level, values = master_diagnostics(diags)
        assert level == DiagnosticStatus.WARN and values['waiting_hands'] == 'left,right'
        assert values['hand_dropouts'] == '0' and values['active_hands'] == 'none'
        hands.sides = ('left', 'right')
        assert probe.wait_count('master/command_pose', 50, 10.0) >= 50, master.output()
        # commands follow the circle: radius 9 cm (noise-free input), frame master
        last = poses[-1][1]
        assert last.header.frame_id == 'master'
        assert abs(math.hypot(last.pose.position.x, last.pose.position.y) - RADIUS) < 0.003
        assert probe.count('master/command_twist') > 0
        speed = math.hypot(twists[-1][1].twist.linear.x, twists[-1][1].twist.linear.y)
        assert abs(speed - RADIUS) < 0.03                 # 1 rad/s on a 9 cm circle

        # the right hand goes silent: the master keeps commanding on the left one
        hands.sides = ('left',)
        mark = len(master.output())     # what the master says from now on
        assert wait_for(lambda: 'right hand silent' in master.output()[mark:], 20.0), \
            master.output()
        assert 'carrying on with left' in master.output()[mark:], master.output()
        before = probe.count('master/command_pose')
        assert probe.wait_count('master/command_pose', before + 80, 20.0) >= before + 80
        hands.value = (math.nan, 0.0)                             # bad samples, survived
        assert wait_for(lambda: int(master_diagnostics(diags)[1].get(
            'dropped_nonfinite_left', 0)) >= 5, 20.0), master_diagnostics(diags)
        hands.value = None
        after_nan = probe.count('master/command_pose')
        assert probe.wait_count('master/command_pose', after_nan + 20, 20.0) >= after_nan + 20
        last = poses[-1][1]
        assert math.isfinite(last.pose.position.x)
        assert abs(math.hypot(last.pose.position.x, last.pose.position.y) - RADIUS) < 0.003
        assert wait_for(lambda: master_diagnostics(diags)[1].get('active_hands') == 'left', 20.0)
        level, values = master_diagnostics(diags)
        assert values['active_hands'] == 'left' and level == DiagnosticStatus.WARN

        hands.sides = ()
        mark = len(master.output())
        # both silent: after the timeout the commands stop, and it says so
        assert wait_for(lambda: 'both hands silent: not commanding' in master.output()[mark:],
                        20.0), master.output()
        # Commands already in flight may still arrive; then none for a second (a busy machine
        # can only delay a command, not make one up).
        assert _settled(probe, 'master/command_pose', 0.5, 20.0)
        stopped = probe.count('master/command_pose')
        time.sleep(1.0)
        assert probe.count('master/command_pose') == stopped
        assert wait_for(lambda: master_diagnostics(diags)[0] == DiagnosticStatus.ERROR, 20.0)
        values = master_diagnostics(diags)[1]
        assert values['active_hands'] == 'none' and values['waiting_hands'] == 'none'
        # the right hand, then the left one (and the left once more if its NaN run outlasted
        # the timeout on a busy machine): one count per drop the master logged
        dropouts = int(values['hand_dropouts'])
        assert dropouts >= 2 and dropouts == master.output().count(' hand silent for > ')
        # stamps of the commands are the fused samples' times: increasing, never in the future
        stamps = np.array([stamp(m) for _, m in poses])
        assert np.all(np.diff(stamps) >= 0.0)
        assert master.alive()
        hands.close()
        code = master.interrupt()
    assert code == 0


@pytest.mark.ros
def test_other_hands_older_first_sample_is_fused_not_dropped():
    """A right sample starts the fusion, then a left one 0.3 ms older arrives: both fused."""
    with Probe() as probe, NodeProcess('master', params_file=config('master.yaml')) as master:
        diags = probe.subscribe('/diagnostics', DiagnosticArray)
        pubs = {side: probe.publisher(f'haptic/{side}/pose', PoseStamped, sensor=True)
                for side in ('left', 'right')}
        assert wait_for(lambda: all(p.get_subscription_count() for p in pubs.values()),
                        20.0), master.output()
        t0 = probe.node.get_clock().now().nanoseconds
        n = 20

        def publish(side, ns):
            msg = PoseStamped()
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
            msg.pose.position.x = RADIUS
            msg.pose.orientation.w = 1.0
            pubs[side].publish(msg)

        # until the master's readers have matched: old right samples (10 s before t0; one
        # still in flight later is dropped as the right's, not the left's), then the sequence
        # restarts the fusion (a gap > hand_timeout) at its first sample, a right one
        warm = [t0 - 10_000_000_000]

        def matched():
            warm[0] += 1_000_000
            publish('right', warm[0])
            return int(master_diagnostics(diags)[1].get('accepted_right', 0)) > 0
        assert wait_for(matched, 20.0), master.output()
        warmed = int(master_diagnostics(diags)[1]['accepted_right'])
        # received in this order (one writer after the other): right first, its stamp later
        sent = [('right', t0 + 300_000)] + [('left', t0 + k * 5_000_000) for k in range(n)]
        sent += [('right', t0 + 300_000 + k * 5_000_000) for k in range(1, n)]
        sent = sent[:2] + sorted(sent[2:], key=lambda item: item[1])
        for side, ns in sent:
            publish(side, ns)

        def handled():
            values = master_diagnostics(diags)[1]
            return (int(values.get('accepted_right', 0)) >= warmed + n and int(values.get(
                'accepted_left', 0)) + int(values.get('dropped_out_of_order_left', 0)) >= n)
        assert wait_for(handled, 20.0), (master_diagnostics(diags), master.output())
        values = master_diagnostics(diags)[1]
        assert values['dropped_out_of_order_left'] == '0', values
        assert values['accepted_left'] == str(n) and int(values['reordered_left']) >= 1
        assert values['restarts'] == '1'
        code = master.interrupt()
    assert code == 0


@pytest.mark.ros
@pytest.mark.parametrize('params, reason', [
    ({'rate': 0.0}, 'rate must be > 0'),
    ({'rate': -100.0}, 'rate'),
    ({'hand_timeout': 0.0}, 'hand_timeout must be > 0'),
    ({'offset_left': [0.0, 1.0]}, 'offset_left needs 3 values'),
])
def test_invalid_parameters_are_refused_with_a_reason(params, reason):
    master = NodeProcess('master', params=params)
    code = master.wait(30.0)
    if code is None:
        master.interrupt()
    assert code == 2, master.output()
    assert reason in master.output()
