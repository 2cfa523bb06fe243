<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tifs_vss</name>
  <version>0.1.0</version>
  <description>The variable-stability system of the Total In-Flight Simulator (AFFDL-TR-72-39) as a ROS 2 node graph: feel system, model computer, model-following controller, gust estimator, servo emulation, safety trip and airframe, with a batch simulator, bag recording and replay, data reduction and an experiment planner.</description>
  <maintainer email="maintainers@tifs-vss.example.org">TIFS VSS maintainers</maintainer>
  <license>Apache-2.0</license>

  <depend>tifs_msgs</depend>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <!-- launch/rig.launch.py (not installable from PyPI: `tifs rig` is the tested path) -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <!-- From PyPI, not rosdep keys on every distribution: eclipse-zenoh, mcap, mcap-ros2-support, aiohttp,
       foxglove-sdk (the live views); tests: playwright with the system chromium. -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
