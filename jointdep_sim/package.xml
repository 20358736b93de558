<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>jointdep_sim</name>
  <version>0.1.0</version>
  <description>A pybullet world of furniture with force feedback and locks, and a fake PR2 node that publishes joint states and the wrist wrench and moves the furniture joints.</description>
  <maintainer email="jointdep-dev@example.org">jointdep developers</maintainer>
  <license>MIT</license>

  <exec_depend>jointdep_core</exec_depend>
  <exec_depend>jointdep_msgs</exec_depend>
  <exec_depend>jointdep_node</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pybullet</exec_depend>
  <!-- robot: pr2 -->
  <exec_depend>example-robot-data</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>

  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
