<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gfvsi_testing</name>
  <version>0.1.0</version>
  <description>Test-only nodes and tools of gfvsi (a proportional controller, a ping-pong probe): not part of the product.</description>
  <maintainer email="maintainers@gfvsi.dev">gfvsi maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>gfvsi_interfaces</exec_depend>
  <exec_depend>gfvsi_common</exec_depend>
  <exec_depend>inverter_plant</exec_depend>
  <exec_depend>gfvsi_bringup</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
