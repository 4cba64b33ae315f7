<?xml version="1.0" encoding="UTF-8"?>
<!--
  ppts_teleop, two hosts, encrypted link. Two transports:
  - UDPv4 bound to loopback (127.0.0.1) only: discovery and data between the processes of one
    machine, which never leave it;
  - TCPv4 with TLS (mutual: each end shows a certificate signed by the link's CA and refuses a
    peer without one) for everything between the two machines.
  The robot's processes listen (the remote on 7610, scara_sim on 7611); the operator's connect
  to them (their initial peers) and listen on no port. This file is the remote's profile; the
  others, and the certificate paths (placeholders here), are made from it by
  `python -m ppts_teleop.tools.fastdds_profiles` (docs/deployment.md).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>ppts_local_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>16</maxInitialPeersRange>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>ppts_tls_tcp</transport_id>
        <type>TCPv4</type>
        <listening_ports>
          <port>7610</port>
        </listening_ports>
        <tls>
          <private_key_file>certs/robot_key.pem</private_key_file>
          <cert_chain_file>certs/robot.pem</cert_chain_file>
          <verify_file>certs/ca.pem</verify_file>
          <verify_mode>
            <verify>VERIFY_PEER</verify>
            <verify>VERIFY_FAIL_IF_NO_PEER_CERT</verify>
          </verify_mode>
          <options>
            <option>DEFAULT_WORKAROUNDS</option>
            <option>NO_SSLV2</option>
            <option>NO_SSLV3</option>
            <option>NO_TLSV1</option>
            <option>NO_TLSV1_1</option>
            <option>NO_COMPRESSION</option>
          </options>
        </tls>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="ppts_two_host_tls" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>ppts_local_udp</transport_id>
          <transport_id>ppts_tls_tcp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <!-- announce every second (default 3 s): a TCP link that failed (peer not yet up)
                 is retried on the next announcement -->
            <leaseAnnouncement>
              <sec>1</sec>
            </leaseAnnouncement>
          </discovery_config>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
