<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vbi_bringup</name>
  <version>0.1.0</version>
  <description>Bringup of the vbi pipeline: the launch file and the one-process demo</description>
  <maintainer email="dev@vbi.local">vbi developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>vbi_sim_node</exec_depend>
  <exec_depend>vbi_identify_node</exec_depend>
  <exec_depend>vbi_tools</exec_depend>
  <exec_depend>vbi_interfaces</exec_depend>
  <exec_depend>vbi_core</exec_depend>
  <exec_depend>vbi_ros</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
