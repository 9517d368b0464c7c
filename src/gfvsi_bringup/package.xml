<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gfvsi_bringup</name>
  <version>0.1.0</version>
  <description>Runs the gfvsi graph: launch files, scenario files and their validation, the scenario runner and the MCAP recorder.</description>
  <maintainer email="maintainers@gfvsi.dev">gfvsi maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>gfvsi_interfaces</exec_depend>
  <exec_depend>gfvsi_common</exec_depend>
  <exec_depend>inverter_plant</exec_depend>
  <exec_depend>pll_refgen</exec_depend>
  <exec_depend>hinf_controller</exec_depend>
  <!-- the presets of the shipped scenarios, found through the controller registry (pr_baseline is not imported) -->
  <exec_depend>pr_baseline</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-pydantic</exec_depend>
  <!-- rosbags and mcap (recover_bag): on PyPI only, so the keys are rosdep's pip keys -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
