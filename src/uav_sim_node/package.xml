<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>uav_sim_node</name>
  <version>0.1.0</version>
  <description>Aircraft plants, the aircraft process, lockstep clock, MCAP recorder, replay and run statistics</description>
  <maintainer email="dev@uavswarm.invalid">uavswarm developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-pydantic</exec_depend>
  <exec_depend>formation_guidance</exec_depend>
  <exec_depend>event_comm</exec_depend>
  <exec_depend>collision_avoidance</exec_depend>
  <exec_depend>planner</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>foxglove-sdk</exec_depend>  <!-- pip (PyPI foxglove-sdk): no rosdep key -->
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
