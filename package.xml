<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>auv_homing_ros</name>
  <version>0.1.0</version>
  <description>
    Sensor-based homing of an underactuated AUV onto a fixed acoustic pinger from USBL TDOAs,
    DVL and AHRS (Lyapunov/backstepping law, with and without known ocean current), with a
    software-in-the-loop simulator and rosbag2-compatible MCAP recording, replay and offline re-run.
  </description>
  <maintainer email="maintainers@auv-homing.invalid">auv_homing_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <!-- mcap and mcap-ros2-support have no rosdep keys: install them with pip
       (requirements.txt) on a Jazzy machine. -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
