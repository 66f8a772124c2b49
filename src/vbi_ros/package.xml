<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vbi_ros</name>
  <version>0.1.0</version>
  <description>ROS 2 helpers shared by the vbi nodes: entry point and spinning, QoS profiles, parameters, type watch, time stamps</description>
  <maintainer email="dev@vbi.local">vbi developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>vbi_core</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <exec_depend>diagnostic_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
