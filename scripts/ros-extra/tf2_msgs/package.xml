<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tf2_msgs</name>
  <version>0.42.0</version>
  <description>
    Minimal stand-in for ROS 2's tf2_msgs (messages only: TFMessage, TF2Error, same
    definitions as upstream), built into the project's venv by scripts/setup-ros-venv.sh
    because tf2_msgs has no PyPI wheel. Lets rclpy subscribe to /tf with the real type
    tf2_msgs/msg/TFMessage. Not installed anywhere else; a real ROS install has the real one.
  </description>
  <maintainer email="flapwing@example.invalid">flapwing developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
