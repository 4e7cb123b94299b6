<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>foxglove_msgs</name>
  <version>3.0.0</version>
  <description>
    The part of Foxglove's foxglove_msgs that flapwing's scene uses (SceneUpdate and the
    primitives it holds, as Foxglove's schema generator writes them), built into the project's
    venv by scripts/setup-ros-venv.sh so that rclpy decodes /flapwing/scene. Not installed
    anywhere else; a ROS install has the real package (ros-DISTRO-foxglove-msgs).
  </description>
  <maintainer email="flapwing@example.invalid">flapwing developers</maintainer>
  <license>MIT</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
