<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>predictive_control</name>
  <version>0.1.0</version>
  <description>Deadbeat and constrained MPC current controllers on the sampled LCL model.</description>
  <maintainer email="maintainers@gfvsi.dev">gfvsi maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>gfvsi_common</exec_depend>
  <exec_depend>inverter_plant</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-pydantic</exec_depend>
  <!-- control (the LTI forms) and daqp: on PyPI only, so the keys are rosdep's pip keys -->
  <exec_depend>python-control-pip</exec_depend>
  <exec_depend>daqp-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
