<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>swarm_bringup</name>
  <version>0.1.0</version>
  <description>Bring-up and tools: the process description, launcher, launch files, sweeps, reports, benches and the ros2-style command line.</description>
  <maintainer email="maintainers@swarm-learning.org">Swarm learning maintainers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>swarm_pso_node</exec_depend>
  <exec_depend>sim_bridge</exec_depend>
  <exec_depend>hw_bridge</exec_depend>
  <exec_depend>swarm_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
