<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rabbit_control</name>
  <version>0.1.0</version>
  <description>RABBIT's walking-control graph: encoder driver, Pinocchio estimator, leg commutation, HZD controller, gait design, MCAP recording, replay and reports.</description>
  <maintainer email="maintainers@rabbit-hzd.org">RABBIT HZD maintainers</maintainer>
  <license>BSD-3-Clause</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rabbit_description</exec_depend>
  <exec_depend>rabbit_runtime</exec_depend>
  <exec_depend>rabbit_msgs</exec_depend>
  <exec_depend>rabbit_sim_bridge</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>mcap</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
