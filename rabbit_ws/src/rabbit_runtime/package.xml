<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rabbit_runtime</name>
  <version>0.1.0</version>
  <description>What every RABBIT node shell shares: settings and their ROS parameters, the node base, QoS per topic class, cycle time and stamps, the cycle join, in-process delivery, diagnostics, process tuning, the executor loop and the graph's topic names.</description>
  <maintainer email="maintainers@rabbit-hzd.org">RABBIT HZD maintainers</maintainer>
  <license>BSD-3-Clause</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rabbit_description</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
