<?xml version="1.0" encoding="UTF-8"?>
<!--
  ppts_teleop, one host: the participant profile every node loads unless the user names one
  (FASTRTPS_DEFAULT_PROFILES_FILE, 2.x; FASTDDS_DEFAULT_PROFILES_FILE, 3.x; nodes/discovery.py).
  It changes one thing: a new participant announces itself 30 times at 100 ms (3 s), not the
  default 5 times (0.4 s), then every 3 s as before. With the default, a process started beside
  running ones often matched them only at one side's next periodic announcement, 1 to 3 s
  later (docs/reliability.md, issue 8). Transports, QoS and the discovery range stay rmw's.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="ppts_teleop_local" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <initialAnnouncements>
              <count>30</count>
              <period>
                <sec>0</sec>
                <nanosec>100000000</nanosec>
              </period>
            </initialAnnouncements>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
