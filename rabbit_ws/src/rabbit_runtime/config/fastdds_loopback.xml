<?xml version="1.0" encoding="UTF-8" ?>
<!--
  RABBIT's default Fast DDS profile: every participant talks over shared memory and UDP on the
  loopback interface only, so no socket is bound to 0.0.0.0 or an external interface (with
  ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST alone, discovery stays local but the sockets still bind
  every interface). env.sh points FASTRTPS_DEFAULT_PROFILES_FILE here unless it is already set;
  set RABBIT_DDS_PROFILE=off (or your own FASTRTPS_DEFAULT_PROFILES_FILE) to run the graph across
  machines (README, "Network").
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- Shared memory with room for an observer that falls behind: a process's port holds 8192
           messages (Fast DDS's default, 512, is 48 samples of this graph's per-cycle topics: a recorder
           held up for 0.3 s lost ~150 of every topic) and each participant's segment 4 MB (default
           512 KB), so the samples a late reader has not taken wait for it (docs/PERFORMANCE.md,
           "A recorder held up loses nothing"; tests/test_recorder_realtime.py). A reader that keeps
           up (every control node) takes each message as it comes: the depth costs it nothing. -->
      <transport_descriptor>
        <transport_id>rabbit_shm</transport_id>
        <type>SHM</type>
        <segment_size>4194304</segment_size>
        <port_queue_capacity>8192</port_queue_capacity>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>rabbit_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="rabbit_loopback" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>rabbit_shm</transport_id>
          <transport_id>rabbit_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
