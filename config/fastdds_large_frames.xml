<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile for raw camera frames between processes on one machine (rmw_fastrtps_cpp).
  Use it in the driver's process (the writer's shared-memory segment is the one that matters)
  and in the tracker's:  export FASTRTPS_DEFAULT_PROFILES_FILE=$PWD/config/fastdds_large_frames.xml

  Why: Fast DDS's default shared-memory segment is 512 KiB per participant, smaller than one
  640x480 rgb8 frame (900 KiB) plus its 16UC1 depth (600 KiB). At 30 Hz the writer reuses the
  segment before the reader has taken the samples and best-effort readers lose them: measured
  with scripts/benchmark_node.py, a receive-only node got 2-15 of 300 colour frames with the
  default profile and 300 of 300 with this one (docs/benchmark.md). 32 MiB holds the reader's
  history (sensor-data QoS keeps 5 samples per topic) several times over; pages are only
  allocated when used. UDP stays for other machines.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>shm_large_frames</transport_id>
      <type>SHM</type>
      <segment_size>33554432</segment_size>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>udp</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="large_frames" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>shm_large_frames</transport_id>
        <transport_id>udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
