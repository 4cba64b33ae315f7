<?xml version="1.0" encoding="UTF-8"?>
<!--
  ppts_teleop, two hosts, plain link: every participant on both machines uses this profile
  (FASTRTPS_DEFAULT_PROFILES_FILE, 2.x; FASTDDS_DEFAULT_PROFILES_FILE, 3.x).
  UDPv4 only (no shared memory: in two network namespaces of one box the shared-memory
  transport would bypass the link), discovery by unicast to the initial peers, no multicast.
  The addresses are those of the test namespaces: on real machines put the operator station's
  and the robot's addresses here (docs/deployment.md). Not encrypted: see fastdds_two_host_tls.xml.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>ppts_udp_unicast</transport_id>
        <type>UDPv4</type>
        <!-- participant ids tried at each peer address (a side runs up to 7 participants) -->
        <maxInitialPeersRange>16</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="ppts_two_host_udp" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>ppts_udp_unicast</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <!-- an explicit (empty = any interface) unicast locator: no multicast locator, so
               nothing listens to multicast and discovery goes by the initial peers only -->
          <metatrafficUnicastLocatorList>
            <locator/>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>10.213.13.1</address></udpv4></locator>
            <locator><udpv4><address>10.213.13.2</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
