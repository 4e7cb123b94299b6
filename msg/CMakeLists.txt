cmake_minimum_required(VERSION 3.16)
project(flapwing_msgs)

# Interface package of flapwing. Built either by colcon or, without a ROS
# install, by scripts/setup-ros-venv.sh with plain CMake against the PyPI
# ROS 2 (Kilted) wheels.

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Coefficients.msg"
  "msg/FourierSeries.msg"
  "msg/WingState.msg"
  "msg/WingAero.msg"
  "msg/WingPower.msg"
  "msg/WingbeatSummary.msg"
  "msg/WingCommand.msg"
  "msg/CommandStatus.msg"
  "msg/DriveSample.msg"
  "msg/SensorFrame.msg"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
