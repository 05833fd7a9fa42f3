cmake_minimum_required(VERSION 3.20)
# C for the generated C code; C++ for the Fast DDS C type support (its serialisers are C++ over Fast-CDR).
project(rotor_rig_msgs C CXX)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/BearingState.msg"
  "msg/ConditionEvent.msg"
  "msg/FaultCommand.msg"
  "msg/FaultEntry.msg"
  "msg/FaultSchedule.msg"
  "msg/FaultStatus.msg"
  "msg/GroundTruth.msg"
  "msg/ProbeBlock.msg"
  "msg/RevolutionFeatures.msg"
  "msg/RubContact.msg"
  "msg/SimStats.msg"
  "msg/SpeedCommand.msg"
  "msg/SpeedState.msg"
  "msg/SpeedStatus.msg"
  "msg/SpeedTrajectory.msg"
  "srv/Reset.srv"
  "srv/StepChunks.srv"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
