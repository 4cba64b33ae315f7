"""Parameters set at runtime over DDS: applied, refused with a reason, or refused as read-only."""
import json

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from harness import config, NodeProcess, wait_for
import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from ros_probe import Probe
from std_msgs.msg import String


def _value(value):
    if isinstance(value, str):
        return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
    if isinstance(value, float):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
    return ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY,
                          double_array_value=[float(v) for v in value])


def _call(probe, client, request, process):
    """
    Call the service; once more if no response came within 10 s.

    rmw_fastrtps drops a response when the client's response reader has not matched the
    service within 100 ms (ros2/rmw_fastrtps#704: "failed to send response (timeout)"), which a
    loaded machine's discovery can exceed. Every request here is idempotent.
    """
    for _ in range(2):
        future = client.call_async(request)
        if wait_for(future.done, 10.0):
            return future.result()
    raise AssertionError(process.output())


def set_params(probe, node, process, **values):
    """Set ``values`` (dotted names with __ for .) on ``node`` at once; return the results."""
    client = probe.node.create_client(SetParameters, f'/{node}/set_parameters')
    assert client.wait_for_service(timeout_sec=20.0), process.output()
    request = SetParameters.Request(parameters=[
        Parameter(name=name.replace('__', '.'), value=_value(v)) for name, v in values.items()])
    return [(r.successful, r.reason) for r in _call(probe, client, request, process).results]


def get_param(probe, node, process, name):
    """Return the value message of parameter ``name`` of ``node``."""
    client = probe.node.create_client(GetParameters, f'/{node}/get_parameters')
    assert client.wait_for_service(timeout_sec=20.0), process.output()
    return _call(probe, client, GetParameters.Request(names=[name]), process).values[0]


def newest(bucket):
    return json.loads(bucket[-1][1].data) if bucket else {}


@pytest.mark.ros
@pytest.mark.slow
def test_remote_applies_trigger_sets_and_refuses_invalid_and_read_only_ones():
    with Probe() as probe:
        summaries = probe.subscribe('remote/summary', String)
        diagnostics = probe.subscribe('/diagnostics', DiagnosticArray)
        remote = NodeProcess('remote', params_file=config('remote.yaml'))
        try:
            assert wait_for(lambda: newest(summaries).get('trigger') == 'static', 30.0), \
                remote.output()
            assert newest(summaries)['trigger_beta'] == [0.2, 0.2]
            # (a) valid: applied from the next control period, the summary shows it.
            assert set_params(probe, 'remote', remote, trigger__kind='dynamic',
                              trigger__beta=[0.3, 0.25]) == [(True, ''), (True, '')]
            assert wait_for(lambda: newest(summaries).get('trigger') == 'dynamic', 10.0)
            assert newest(summaries)['trigger_beta'] == [0.3, 0.25]
            # (b) invalid: refused with the reason, nothing changes.
            ok, reason = set_params(probe, 'remote', remote, trigger__gamma=[0.1])[0]
            assert not ok and 'trigger.gamma needs 2 values' in reason
            ok, reason = set_params(probe, 'remote', remote, trigger__kind='sometimes')[0]
            assert not ok and 'trigger.kind must be one of' in reason
            # (c) read-only: refused by ROS with its reason, the value kept.
            ok, reason = set_params(probe, 'remote', remote, controller__T=2.0)[0]
            assert not ok and 'read-only' in reason
            assert get_param(probe, 'remote', remote, 'controller.T').double_value == 1.0
            assert newest(summaries)['T'] == 1.0
            # The diagnostics: the controller status, and the rate check of the idle input.
            seen = {}
            for _, msg in list(diagnostics):
                seen.update({s.name: s for s in msg.status})
            assert seen['remote: controller'].hardware_id == 'remote'
            rate = seen['remote: delayed/command_pose rate']
            assert rate.hardware_id == 'remote/rates'
            assert rate.level in (DiagnosticStatus.OK, DiagnosticStatus.ERROR)  # 1st: collecting
            assert wait_for(lambda: any(
                s.name == 'remote: delayed/command_pose rate' and
                s.level == DiagnosticStatus.ERROR for s in diagnostics[-1][1].status), 5.0)
            assert remote.interrupt() == 0
        finally:
            if remote.alive():
                remote.interrupt()


@pytest.mark.ros
def test_scara_sim_applies_max_catch_up_and_keeps_its_plant_read_only():
    with Probe() as probe:
        sim = NodeProcess('scara_sim', params_file=config('scara_sim.yaml'))
        try:
            assert set_params(probe, 'scara_sim', sim, max_catch_up=0.05) == [(True, '')]
            assert wait_for(lambda: 'max_catch_up now 0.05 s' in sim.output(), 10.0)
            assert get_param(probe, 'scara_sim', sim, 'max_catch_up').double_value == 0.05
            ok, reason = set_params(probe, 'scara_sim', sim, max_catch_up=5.0)[0]
            assert not ok and 'max_catch_up' in reason
            ok, reason = set_params(probe, 'scara_sim', sim, effort_limit=[1.0, 1.0])[0]
            assert not ok and 'read-only' in reason
            assert list(get_param(probe, 'scara_sim', sim,
                                  'effort_limit').double_array_value) == [40.0, 20.0]
            assert sim.interrupt() == 0
        finally:
            if sim.alive():
                sim.interrupt()
