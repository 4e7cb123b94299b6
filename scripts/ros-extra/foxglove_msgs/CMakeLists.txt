cmake_minimum_required(VERSION 3.16)
project(foxglove_msgs)

# The foxglove_msgs types of flapwing's scene (SceneUpdate and what it holds), for the PyPI-wheel
# venv (scripts/setup-ros-venv.sh); msg/ links to data/ros2msg/foxglove_msgs, the texts the
# recordings embed (made by Foxglove's generator, tests/foxglove/gen_foxglove_msgs.mjs).
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ArrowPrimitive.msg"
  "msg/Color.msg"
  "msg/CubePrimitive.msg"
  "msg/CylinderPrimitive.msg"
  "msg/KeyValuePair.msg"
  "msg/LinePrimitive.msg"
  "msg/ModelPrimitive.msg"
  "msg/SceneEntity.msg"
  "msg/SceneEntityDeletion.msg"
  "msg/SceneUpdate.msg"
  "msg/SpherePrimitive.msg"
  "msg/TextPrimitive.msg"
  "msg/TriangleListPrimitive.msg"
  DEPENDENCIES builtin_interfaces geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
