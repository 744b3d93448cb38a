<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tti_sensor_sim</name>
  <version>0.1.0</version>
  <description>The simulated six-sensor imaging UV missile-warning sensor (uv_imager): frames of a point-source engagement through a scattering, absorbing atmosphere, with the engagement truth.</description>
  <maintainer email="tti-maintainers@example.org">TTI maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>tti_msgs</exec_depend>
  <exec_depend>tti_core</exec_depend>
  <exec_depend>tti_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
