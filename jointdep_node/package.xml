<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>jointdep_node</name>
  <version>0.1.0</version>
  <description>The rclpy plumbing every jointdep node and command-line verb shares: the start-and-shutdown pattern, validated parameters, QoS profiles, MoveJoints refusals and outcomes, a private context for verbs, and process groups.</description>
  <maintainer email="jointdep-dev@example.org">jointdep developers</maintainer>
  <license>MIT</license>

  <exec_depend>jointdep_core</exec_depend>
  <exec_depend>jointdep_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
