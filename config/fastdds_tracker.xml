<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Copyright 2026 mmdff_ros maintainers
  SPDX-License-Identifier: MIT

  Fast DDS profile the tracker node applies to its own process when the user set none
  (mmdff_ros/ros/fastdds.py): the node receives over UDP only, with a 4 MiB socket buffer.

  Why: with Fast DDS's default profile a writer on the same machine sends through its own
  512 KiB shared-memory segment, smaller than one 640x480 rgb8 frame; at 30 Hz it overwrites
  fragments the reader has not taken yet, and reliable writers resend them a heartbeat later
  (frames arrive in bursts, up to 0.6 s late), best-effort ones lose them. A reader that offers
  only UDP locators makes the writer send over the loopback, where the kernel's receive buffer
  holds the bursts. Measured with a bare listener of scripts/benchmark_node.py's camera (30 Hz,
  640x480 rgb8 + 16UC1, default profile in the camera, load 7-15): reliable camera, pair
  arrival p95 100-125 ms and 3-8 % of colour frames lost with the default profile, 9-15 ms and
  none lost with this one; best-effort camera 112 of 600 pairs, with this one 600 of 600.
  The kernel caps the buffer at net.core.rmem_max (stock Linux: 208 KiB; emulated here: a bare
  listener got the reliable camera's pairs p95 60-93 ms, none lost, and the best-effort
  camera's 288 of 600; the tracker at load 15 lost 260 of 1200 depth frames of the reliable
  camera, 8.6 results/s): raise it with `sysctl -w net.core.rmem_max=4194304`.
  The locator 0.0.0.0 stands for every interface, so cameras on other machines still reach the
  node; it also keeps the shared-memory transport that ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
  adds from announcing locators for the data.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>udp_large_buffer</transport_id>
      <type>UDPv4</type>
      <receiveBufferSize>4194304</receiveBufferSize>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="mmdff_tracker" is_default_profile="true">
    <rtps>
      <defaultUnicastLocatorList>
        <locator><udpv4><address>0.0.0.0</address></udpv4></locator>
      </defaultUnicastLocatorList>
      <userTransports>
        <transport_id>udp_large_buffer</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
