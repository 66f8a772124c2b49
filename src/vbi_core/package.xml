<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vbi_core</name>
  <version>0.1.0</version>
  <description>Drive-by bridge damping identification: physics, identification and bag I/O (no rclpy).</description>
  <maintainer email="dev@vbi.local">vbi developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <exec_depend>python3-lz4</exec_depend>
  <!-- rosbags (bag reading/writing) has no rosdep key: pip install rosbags (see the README) -->
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
