# The rosdep keys the package.xml files use, copied by hand from ros/rosdistro, so that the test
# beside this file (test_package_xml.py) can check every dependency without a network:
# - ros_packages: packages released for Jazzy (jazzy/distribution.yaml: the release repository
#   whose `packages` list names it, and its release version at that commit);
# - system: keys of rosdep/python.yaml, each with its Ubuntu rule as written there (apt packages,
#   or pip packages) and the Python modules it provides (what the test maps imports to).
# Add a key only after finding it in those files; rosdep resolves nothing else.
source:
  repository: ros/rosdistro
  commit: 8468e88ccd523427f9131e39d2af0938f1c298b2
  date: 2026-08-22
  files: [jazzy/distribution.yaml, rosdep/python.yaml]
  platforms: ubuntu noble (jazzy/distribution.yaml release_platforms)

ros_packages:
  ament_cmake: {repository: ament_cmake, version: 2.5.6-2}
  ament_index_python: {repository: ament_index, version: 1.8.4-1}
  builtin_interfaces: {repository: rcl_interfaces, version: 2.0.4-1}
  diagnostic_msgs: {repository: common_interfaces, version: 5.3.8-1}
  domain_coordinator: {repository: ament_cmake_ros, version: 0.12.1-1}
  launch: {repository: launch, version: 3.4.11-1}
  launch_ros: {repository: launch_ros, version: 0.26.12-1}
  rcl_interfaces: {repository: rcl_interfaces, version: 2.0.4-1}
  rclpy: {repository: rclpy, version: 7.1.11-1}
  ros2launch: {repository: launch_ros, version: 0.26.12-1}
  rosgraph_msgs: {repository: rcl_interfaces, version: 2.0.4-1}
  rosidl_default_generators: {repository: rosidl_defaults, version: 1.6.1-1}
  rosidl_default_runtime: {repository: rosidl_defaults, version: 1.6.1-1}
  sensor_msgs: {repository: common_interfaces, version: 5.3.8-1}
  std_msgs: {repository: common_interfaces, version: 5.3.8-1}

system:
  python3-numpy: {file: rosdep/python.yaml, ubuntu: {apt: [python3-numpy]}, imports: [numpy]}
  python3-scipy: {file: rosdep/python.yaml, ubuntu: {apt: [python3-scipy]}, imports: [scipy]}
  python3-yaml: {file: rosdep/python.yaml, ubuntu: {apt: [python3-yaml]}, imports: [yaml]}
  python3-tqdm: {file: rosdep/python.yaml, ubuntu: {apt: [python3-tqdm]}, imports: [tqdm]}
  python3-matplotlib: {file: rosdep/python.yaml, ubuntu: {apt: [python3-matplotlib]}, imports: [matplotlib]}
  python3-pil: {file: rosdep/python.yaml, ubuntu: {apt: [python3-pil]}, imports: [PIL]}
  python3-pytest: {file: rosdep/python.yaml, ubuntu: {apt: [python3-pytest]}, imports: [pytest]}
  python3-pytest-timeout: {file: rosdep/python.yaml, ubuntu: {apt: [python3-pytest-timeout]}, imports: [pytest_timeout]}
  python3-hypothesis: {file: rosdep/python.yaml, ubuntu: {apt: [python3-hypothesis]}, imports: [hypothesis]}
  # pip keys: rosdep installs them with pip as root; on Ubuntu 24.04 (PEP 668) only with
  # PIP_BREAK_SYSTEM_PACKAGES=1 (rosdep's doc/pip_and_pep_668.rst)
  python3-rosbags-pip: {file: rosdep/python.yaml, ubuntu: {pip: [rosbags]}, imports: [rosbags]}
  # no key for mcap alone: PyPI's mcap-ros2-support requires it (Requires-Dist: mcap>=1.6.0), and
  # mcap requires lz4 and zstandard (Requires-Dist), which have no key either: the bag code's own
  # chunk compression and decompression come with it
  mcap-ros2-support: {file: rosdep/python.yaml, ubuntu: {pip: [mcap-ros2-support]}, imports: [mcap_ros2, mcap, lz4, zstandard]}

# Imported where a feature is optional, with no rosdep key: not declared, and said so here.
optional_imports:
  distributed: "tti_core.evaluation.runner only (tti-eval on a Dask cluster): pip install distributed"
