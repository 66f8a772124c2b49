<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profiles of the vbi pipeline (rmw_fastrtps_cpp, ROS 2 Jazzy, Fast DDS 2.14).

  Fast DDS caps every DataWriter's and DataReader's history at resource_limits.max_samples =
  5000 samples by default, whatever history depth the code asks for: 0.6 s of one 8192 Hz axle
  stream, against the 16384 (2 s) of vbi_ros.qos.SENSOR_QOS. These default profiles raise the
  limits so that the depths of vbi_ros.qos apply (tests/test_fastdds_profile.py checks them
  against qos.py). With RMW_FASTRTPS_USE_QOS_FROM_XML unset (the default), history, reliability
  and durability stay the code's QoS.

  Two more settings keep a RELIABLE 8192 Hz stream whole on a busy machine (session 20,
  benchmarks/bench_pipeline.py with its load option, 10 crossings per run, one core kept
  busy: without them 6 of 8 runs lost samples, 941-20000 of 291650 per axle in short gaps, in
  the identifier or the bag, up to 7 crossings rejected; with them none in 18 of 18 runs
  (LOCALHOST and SUBNET; 8 with the shipped identifier, 10 with a worker-process variant that
  was dropped); each setting alone still lost samples (heartbeat only 22396 / 1760, transport
  only 48261 / 0, identification at nice -10 / 0)):
  - a shared-memory transport with a 16 MB segment and a 16384-message port (Fast DDS's default:
    512 KB and 512 messages, 30-60 ms of the two axle streams): a reader descheduled for longer
    lost what its port could not hold. With it, the UDPv4 transport for discovery and other
    hosts, as Fast DDS's built-in transports would have it (with ROS_AUTOMATIC_DISCOVERY_RANGE
    LOCALHOST, rmw_fastrtps appends a default shared-memory and a UDPv4 transport behind these;
    the data goes by the first of each kind);
  - a writer heartbeat every 0.1 s instead of 3 s: a reader asks for what it missed only on a
    heartbeat, and a KEEP_LAST history of 16384 samples holds only 2 s of one stream, so with
    the default every gap was lost for good before it could be asked for.

  Use: FASTRTPS_DEFAULT_PROFILES_FILE=<this file> (the launch file and vbi_demo set it).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <profiles>
        <transport_descriptors>
            <transport_descriptor>
                <transport_id>vbi_shm</transport_id>
                <type>SHM</type>
                <segment_size>16777216</segment_size>
                <port_queue_capacity>16384</port_queue_capacity>
            </transport_descriptor>
            <transport_descriptor>
                <transport_id>vbi_udp</transport_id>
                <type>UDPv4</type>
            </transport_descriptor>
        </transport_descriptors>
        <participant profile_name="vbi_default_participant" is_default_profile="true">
            <rtps>
                <userTransports>
                    <transport_id>vbi_shm</transport_id>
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
