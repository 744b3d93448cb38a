<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tti_ros</name>
  <version>0.1.0</version>
  <description>Shared rclpy helpers of the TTI suite: declared and validated parameter tables, /diagnostics reporting, QoS profiles, and conversions between tti_core arrays and tti_msgs.</description>
  <maintainer email="tti-maintainers@example.org">TTI maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>tti_msgs</exec_depend>
  <exec_depend>tti_core</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- bagio.py writes and reads the bags with rosbags and mcap, from pip through rosdep (rosdistro's
       rosdep/python.yaml: python3-rosbags-pip installs rosbags; mcap-ros2-support installs
       mcap-ros2-support, which requires mcap, which requires lz4 and zstandard). Ubuntu 24.04: PIP_BREAK_SYSTEM_PACKAGES=1 rosdep install ... -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
