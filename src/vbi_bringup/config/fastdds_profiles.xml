<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profiles of the vbi pipeline (rmw_fastrtps_cpp, ROS 2 Jazzy, Fast DDS 2.14).

  Fast DDS caps every DataWriter's and DataReader's history at resource_limits.max_samples =
  5000 samples by default, whatever history depth the code asks for: 0.6 s of one 8192 Hz axle
  stream, against the 16384 (2 s) of vbi_ros.qos.SENSOR_QOS. These default profiles raise the
  limits so that the depths of vbi_ros.qos apply (tests/test_fastdds_profile.py checks them
  against qos.py). With RMW_FASTRTPS_USE_QOS_FROM_XML unset (the default), history, reliability
  and durability stay the code's QoS.

  Three more settings keep every RELIABLE stream whole and its pace kept, on a busy machine and
  when a node dies:
  - user data goes by UDPv4 only (defaultUnicastLocatorList: a UDPv4 locator on every
    interface; no shared-memory transport of ours), never by Fast DDS's shared-memory
    transport. A reader SIGKILLed while its receive thread held its shared-memory port's
    mutex leaves that mutex locked for good: every writer sending to it then blocked in
    SharedMemManager::Port::regenerate_port on each sample until the dead participant's lease
    ran out, and the simulator at real time stalled for 25-130 s (session 21: 2 of 4 kills
    with the shared-memory profile; a restarted reader took over the dead one's port and heard
    nothing). A UDP datagram to a dead reader's port is dropped by the kernel: nobody waits.
    With ROS_AUTOMATIC_DISCOVERY_RANGE LOCALHOST rmw_fastrtps still appends a default
    shared-memory transport (its 512 KB segment per process; vbi_ros.shm removes the ones dead
    processes left), but no endpoint announces a shared-memory locator, so no data takes it;
  - a 8 MB socket receive buffer (Fast DDS's default is the OS's, 208 KB on Debian: 10-20 ms of
    the two axle streams). Linux caps it at net.core.rmem_max (Fast DDS then warns and uses the
    cap): raise that (sysctl net.core.rmem_max=8388608) on a vehicle computer. What a
    descheduled reader still loses is asked for again on the next heartbeat:
  - a writer heartbeat every 0.1 s instead of 3 s: a reader asks for what it missed only on a
    heartbeat, and a KEEP_LAST history of 16384 samples holds only 2 s of one stream, so with
    the default every gap was lost for good before it could be asked for (session 20: with the
    shared-memory transport each setting alone still lost samples, both together none in 18
    runs; the UDPv4 measurements are in README.md).

  Use: FASTRTPS_DEFAULT_PROFILES_FILE=<this file> (the launch file and vbi_demo set it).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <profiles>
        <transport_descriptors>
            <transport_descriptor>
                <transport_id>vbi_udp</transport_id>
                <type>UDPv4</type>
                <receiveBufferSize>8388608</receiveBufferSize>
            </transport_descriptor>
        </transport_descriptors>
        <participant profile_name="vbi_default_participant" is_default_profile="true">
            <rtps>
                <defaultUnicastLocatorList>
                    <locator>
                        <udpv4/>
                    </locator>
                </defaultUnicastLocatorList>
                <userTransports>
                    <transport_id>vbi_udp</transport_id>
                </userTransports>
                <useBuiltinTransports>false</useBuiltinTransports>
            </rtps>
        </participant>
        <data_writer profile_name="vbi_default_data_writer" is_default_profile="true">
            <topic>
                <resourceLimitsQos>
                    <max_samples>163840</max_samples>
                    <max_instances>10</max_instances>
                    <max_samples_per_instance>16384</max_samples_per_instance>
                    <allocated_samples>100</allocated_samples>
                </resourceLimitsQos>
            </topic>
            <times>
                <heartbeatPeriod>
                    <sec>0</sec>
                    <nanosec>100000000</nanosec>
                </heartbeatPeriod>
            </times>
        </data_writer>
        <data_reader profile_name="vbi_default_data_reader" is_default_profile="true">
            <topic>
                <resourceLimitsQos>
                    <max_samples>163840</max_samples>
                    <max_instances>10</max_instances>
                    <max_samples_per_instance>16384</max_samples_per_instance>
                    <allocated_samples>100</allocated_samples>
                </resourceLimitsQos>
            </topic>
        </data_reader>
    </profiles>
</dds>
