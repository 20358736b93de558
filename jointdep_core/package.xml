<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>jointdep_core</name>
  <version>0.1.0</version>
  <description>The mathematics of jointdep without ROS: world files, the joint dependency model, change-point detection and exploration strategies (Kulick, Otte and Toussaint, ICRA 2015).</description>
  <maintainer email="jointdep-dev@example.org">jointdep developers</maintainer>
  <license>MIT</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- jointdep_core.kinematics (proprioception of held furniture) -->
  <exec_depend>pinocchio</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
