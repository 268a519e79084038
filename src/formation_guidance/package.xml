<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>formation_guidance</name>
  <version>0.1.0</version>
  <description>Formation guidance: reference trajectories and tracking laws</description>
  <maintainer email="dev@uavswarm.invalid">uavswarm developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pydantic</exec_depend>
  <exec_depend>collision_avoidance</exec_depend>
  <exec_depend>event_comm</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
