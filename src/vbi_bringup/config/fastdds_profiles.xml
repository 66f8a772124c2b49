<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profiles of the vbi pipeline (rmw_fastrtps_cpp, ROS 2 Jazzy, Fast DDS 2.14).

  Fast DDS caps every DataWriter's and DataReader's history at resource_limits.max_samples =
  5000 samples by default, whatever history depth the code asks for: 0.6 s of one 8192 Hz axle
  stream, against the 16384 (2 s) of vbi_ros.qos.SENSOR_QOS. These default profiles raise the
  limits so that the depths of vbi_ros.qos apply (tests/test_fastdds_profile.py checks them
  against qos.py). Only resource limits are set: with RMW_FASTRTPS_USE_QOS_FROM_XML unset (the
  default), history, reliability and durability stay the code's QoS.

  Use: FASTRTPS_DEFAULT_PROFILES_FILE=<this file> (the launch file and vbi_demo set it).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <profiles>
        <data_writer profile_name="vbi_default_data_writer" is_default_profile="true">
            <topic>
                <resourceLimitsQos>
                    <max_samples>163840</max_samples>
                    <max_instances>10</max_instances>
                    <max_samples_per_instance>16384</max_samples_per_instance>
                    <allocated_samples>100</allocated_samples>
                </resourceLimitsQos>
            </topic>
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
