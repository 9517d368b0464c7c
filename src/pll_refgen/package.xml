<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pll_refgen</name>
  <version>0.1.0</version>
  <description>SOGI-SRF-PLL and the current-reference generator (P/Q set-points to i_ref).</description>
  <maintainer email="maintainers@gfvsi.dev">gfvsi maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>gfvsi_interfaces</exec_depend>
  <exec_depend>gfvsi_common</exec_depend>
  <exec_depend>inverter_plant</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-pydantic</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
