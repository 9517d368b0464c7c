<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS default participant profile for the graphs run_scenario starts (its node processes and its own client).
  A participant announces itself every 100 ms for its first 5 s instead of 5 times (Fast DDS's default), then every
  3 s as usual. Measured here with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST: a participant that joins after an
  existing one's first announcements is found only at that one's next periodic announcement, 2.3-3.6 s later; with
  this profile, within 0.1 s while the existing one is in its first 5 s, which covers the start of every node.
  Writers send a heartbeat every 50 ms instead of 3 s: a sample lost on UDP is resent at the next heartbeat, and
  at a gate, when traffic stops, the run waited up to 3 s for it.
  The participant lease stays Fast DDS's default, 20 s: a node silent for longer (killed, or stopped) is dropped,
  and only then does the plant's watchdog take its controller for dead; a stall shorter than that changes nothing.
  A FASTRTPS_DEFAULT_PROFILES_FILE of your own replaces this one (processes.graph_environment).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="gfvsi_graph" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <initialAnnouncements>
              <count>50</count>
              <period><sec>0</sec><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <data_writer profile_name="gfvsi_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
