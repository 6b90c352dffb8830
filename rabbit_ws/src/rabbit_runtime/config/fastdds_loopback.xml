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
      <transport_descriptor>
        <transport_id>rabbit_shm</transport_id>
        <type>SHM</type>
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
