<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tti_core</name>
  <version>0.1.0</version>
  <description>Pure-Python core of the passive UV time-to-intercept suite: atmosphere and scattering physics, the six-sensor imager model, ring sums, the thesis and improved estimators, and evaluation. No ROS dependency.</description>
  <maintainer email="tti-maintainers@example.org">TTI maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <!-- optional, no rosdep key: distributed (tti-eval on a Dask cluster), pip install distributed -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
