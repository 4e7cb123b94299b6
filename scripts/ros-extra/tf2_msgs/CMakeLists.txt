cmake_minimum_required(VERSION 3.16)
project(tf2_msgs)

# Messages-only copy of ROS 2's tf2_msgs for the PyPI-wheel venv (scripts/setup-ros-venv.sh).
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  "msg/TF2Error.msg"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
