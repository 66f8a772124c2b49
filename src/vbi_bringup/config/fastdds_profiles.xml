<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profiles of the vbi pipeline (rmw_fastrtps_cpp, ROS 2 Jazzy, Fast DDS 2.14).

  Fast DDS caps every DataWriter's and DataReader's history at resource_limits.max_samples =
  5000 samples by default, whatever history depth the code asks for: 0.6 s of one 8192 Hz axle
  stream, against the 16384 (2 s) of vbi_ros.qos.SENSOR_QOS. These default profiles raise the
  limits so that the depths of vbi_ros.qos apply (tests/test_fastdds_profile.py checks them
  against qos.py). With RMW_FASTRTPS_USE_QOS_FROM_XML unset (the default), history, reliability
  and durability stay the code's QoS.

  Two more settings keep every RELIABLE stream whole, and its pace kept when a node dies:
  - user data goes by UDPv4 only (defaultUnicastLocatorList: a UDPv4 locator on every
    interface), never by Fast DDS's shared-memory transport. A reader SIGKILLed while its
    receive thread held its shared-memory port's mutex leaves that mutex locked for good:
    every writer sending to it then blocked in SharedMemManager::Port::regenerate_port on each
    sample until the dead participant's lease ran out, and the simulator at real time stalled
    for 13-129 s (session 21: 2 of 4 kills); a restarted reader took over the dead one's port
    and heard nothing. A UDP datagram to a dead reader's port is dropped by the kernel: nobody
    waits. The transports stay Fast DDS's built-in ones, or rmw_fastrtps's with
    ROS_AUTOMATIC_DISCOVERY_RANGE LOCALHOST (a shared-memory and a UDPv4 one; a UDPv4
    transport of this file's would be a second one there, and Fast DDS sends every datagram
    by each: 2.0 datagrams per sample measured). Their shared-memory transport still maps a
    512 KB segment per process, which no endpoint announces; vbi_ros.shm removes the ones
    dead processes left;
  - the sockets keep the OS's buffer sizes (208 KB on Debian, 10-20 ms of the two axle
    streams): what a descheduled reader loses is asked for again on the next heartbeat. (A
    listenSocketBufferSize here would also size the built-in shared-memory segment, to twice
    it, under SUBNET discovery; raise net.core.rmem_default on a vehicle computer instead.)
  - a writer heartbeat every 0.1 s instead of 3 s: a reader asks for what it missed only on a
    heartbeat, and a KEEP_LAST history of 16384 samples holds only 2 s of one stream, so with
    the default every gap was lost for good before it could be asked for.
  The measurements (losses under load, pace, kills) are in README.md.

  Use: FASTRTPS_DEFAULT_PROFILES_FILE=<this file> (the launch file and vbi_demo set it).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <profiles>
        <participant profile_name="vbi_default_participant" is_default_profile="true">
            <rtps>
                <defaultUnicastLocatorList>
                    <locator>
                        <udpv4/>
                    </locator>
                </defaultUnicastLocatorList>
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
