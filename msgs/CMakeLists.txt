cmake_minimum_required(VERSION 3.16)
project(swarm_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Proximity.msg"
  "msg/RobotPose2D.msg"
  "msg/TrackedPoses.msg"
  "msg/Candidate.msg"
  "msg/PersonalBests.msg"
  "msg/LearnerStatus.msg"
  "msg/BridgeStatus.msg"
  "msg/RangeBearing.msg"
  "srv/Pause.srv"
  "srv/Reset.srv"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
