<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS (rmw_fastrtps_cpp) profile: every participant of this process uses loopback UDP and shared memory
     only, so no socket is bound to another interface and nothing is reachable from off the machine.
     ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST alone limits whom discovery talks to, not where sockets listen.
     Applied with FASTRTPS_DEFAULT_PROFILES_FILE=<this file> (the Makefile, .ci/run, the tests and the demo set it).
     A cell whose nodes run on several computers needs its own profile (or SROS2): see README "Network exposure". -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>vistamp_loopback_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>vistamp_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="vistamp_loopback_only" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>vistamp_loopback_udp</transport_id>
          <transport_id>vistamp_shm</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
