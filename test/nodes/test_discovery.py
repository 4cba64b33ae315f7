"""The one-host Fast DDS profile: what it sets, and that a profile the user named is kept."""
import xml.etree.ElementTree as ET

from ppts_teleop.nodes.discovery import PROFILE_VARIABLES, use_local_profile

NS = {'f': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}


def test_the_profile_is_set_for_fast_dds_2_and_3_and_only_lengthens_the_initial_announcements():
    environ = {}
    path = use_local_profile(environ)
    assert path is not None and all(environ[name] == path for name in PROFILE_VARIABLES)
    participants = ET.parse(path).getroot().findall('f:profiles/f:participant', NS)
    assert len(participants) == 1 and participants[0].get('is_default_profile') == 'true'
    builtin = participants[0].find('f:rtps/f:builtin', NS)
    # one setting, the rest stays rmw's and Fast DDS's: transports, QoS, the discovery range
    assert [e.tag.split('}')[1] for e in builtin.iter()] == [
        'builtin', 'discovery_config', 'initialAnnouncements', 'count', 'period', 'sec',
        'nanosec']
    announcements = builtin.find('f:discovery_config/f:initialAnnouncements', NS)
    count = int(announcements.find('f:count', NS).text)
    period = (int(announcements.find('f:period/f:sec', NS).text)
              + 1e-9 * int(announcements.find('f:period/f:nanosec', NS).text))
    assert count == 30 and period == 0.1      # 3 s of announcements: as long as the 3 s period


def test_a_profile_the_user_or_a_tool_named_is_kept():
    for name in PROFILE_VARIABLES:
        environ = {name: 'mine.xml'}
        assert use_local_profile(environ) is None and environ == {name: 'mine.xml'}
