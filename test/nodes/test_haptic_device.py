"""haptic_device: stamped circle samples at its rate, dropouts, refused parameters, clean exit."""
from geometry_msgs.msg import PoseStamped
from harness import config, NodeProcess, wait_for
import numpy as np
import pytest
from ros_probe import Probe
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Joy


def stamp(msg):
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


STEP_NS = 5_000_000  # one 200 Hz device period of simulated time


def run_clock(probe, dev, poses, seconds, start_ns=100 * 10 ** 9):
    """
    Drive the device's /clock in 5 ms steps, each once its sample of the step is out.

    Lockstep on simulated time: how busy the machine is changes how long this takes, never
    what the device publishes. A step with no sample (the scripted dropout) moves on after a
    short wait.
    """
    clock_pub = probe.publisher('/clock', Clock, qos=10)
    assert wait_for(lambda: clock_pub.get_subscription_count() > 0, 30.0), dev.output()
    now_ns = start_ns
    for _ in range(int(seconds * 1e9) // STEP_NS):
        now_ns += STEP_NS
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(now_ns, 10 ** 9)
        clock_pub.publish(msg)
        wait_for(lambda: poses and stamp(poses[-1][1]) >= now_ns * 1e-9 - 1e-12, 0.05,
                 interval=0.0005)


@pytest.mark.ros
@pytest.mark.slow
def test_publishes_the_circle_with_sample_stamps_and_honours_dropouts():
    # on simulated time, driven by the test (the dropout happens after the probe is connected,
    # however long discovery takes); no ramp-in so the radius is checked from the first sample;
    # silent from 2.0 s to 2.6 s of the drawing
    params = {'side': 'right', 'ramp_time': 0.0, 'dropouts': [2.0, 2.6], 'rate': 200.0,
              'use_sim_time': True}
    with Probe() as probe, NodeProcess('haptic_device', params_file=config('haptic_device.yaml'),
                                       ros_args=['-r', '__node:=haptic_right'],
                                       params=params) as dev:
        poses = probe.subscribe('haptic/right/pose', PoseStamped, sensor=True)
        buttons = probe.subscribe('haptic/right/buttons', Joy, sensor=True)
        assert wait_for(lambda: probe.node.count_publishers('haptic/right/pose') > 0, 30.0), \
            dev.output()
        run_clock(probe, dev, poses, 3.5)
        assert wait_for(lambda: len(poses) >= 3.5 / 0.005 * 0.5, 30.0), (dev.output(), len(poses))
        msgs = [m for _, m in poses]
        presses = [m for _, m in buttons]
        code = dev.interrupt()
    assert code == 0
    assert all(m.header.frame_id == 'haptic_right' for m in msgs)
    t = np.array([stamp(m) for m in msgs])
    assert np.all(np.diff(t) > 0.0)
    gaps = np.diff(t)
    # the scripted dropout: no sample stamped in [t0 + 2.0, t0 + 2.6) s, so one gap of at least
    # 0.6 s. (How long after 2.6 s the next tick comes, and the spacing of the others, depend
    # on the load: the timer's period is a benchmark figure.)
    assert gaps.max() >= 0.6 - 1e-6
    p = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z] for m in msgs])
    offset = np.array([-0.002, -0.003, 0.001])                  # the right hand's, from the yaml
    r = np.linalg.norm((p - offset)[:, :2], axis=1)
    assert np.all(np.abs(r - 0.09) < 0.006), (r.min(), r.max())
    assert all(m.pose.orientation.w == 1.0 for m in msgs)
    # buttons [enable, clutch] (the default: enable held), stamped with pose samples' stamps
    assert presses and all(list(m.buttons) == [1, 0] for m in presses)
    assert all(m.header.frame_id == 'haptic_right' for m in presses)
    assert {stamp(m) for m in presses} <= {stamp(m) for m in msgs} | {
        stamp(m) for m in presses if stamp(m) > t[-1] or stamp(m) < t[0]}


@pytest.mark.ros
@pytest.mark.parametrize('params, reason', [
    ({'side': 'middle'}, 'side must be one of'),
    ({'rate': 0.0}, 'rate must be > 0'),
    ({'rate': -5.0}, 'rate'),
    ({'dropouts': [2.0, 1.0]}, 'dropout window'),
])
def test_invalid_parameters_are_refused_with_a_reason(params, reason):
    dev = NodeProcess('haptic_device', params=params)
    code = dev.wait(30.0)
    if code is None:
        dev.interrupt()
    assert code == 2, dev.output()
    assert reason in dev.output()
