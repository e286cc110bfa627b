# The shipped ROS 2 message types (rosidl wire-compatible IDL, docs/messages.md): one
# header-only target, icom::messages (`#include <geometry_msgs/msg/PoseStamped.hpp>`).
# Installed: the headers under include/icom_messages, the IDL under share/icom/msg
# (ICOM_MESSAGES_IDL_DIR), which icom_add_messages searches, so users' IDL can include them.
set(ICOM_MESSAGE_IDL
  builtin_interfaces/msg/Time.idl
  std_msgs/msg/Header.idl
  std_msgs/msg/String.idl
  geometry_msgs/msg/Point.idl
  geometry_msgs/msg/Vector3.idl
  geometry_msgs/msg/Quaternion.idl
  geometry_msgs/msg/Pose.idl
  geometry_msgs/msg/PoseStamped.idl
  geometry_msgs/msg/Twist.idl
  geometry_msgs/msg/TwistStamped.idl
  geometry_msgs/msg/Transform.idl
  geometry_msgs/msg/TransformStamped.idl
  geometry_msgs/msg/PoseWithCovariance.idl
  geometry_msgs/msg/TwistWithCovariance.idl
  sensor_msgs/msg/Image.idl
  sensor_msgs/msg/CameraInfo.idl
  sensor_msgs/msg/RegionOfInterest.idl
  sensor_msgs/msg/Imu.idl
  sensor_msgs/msg/PointField.idl
  sensor_msgs/msg/PointCloud2.idl
  stereo_msgs/msg/DisparityImage.idl
  nav_msgs/msg/Odometry.idl
  example_interfaces/srv/AddTwoInts.idl
  std_srvs/srv/SetBool.idl)
icom_add_messages(icom_messages BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR} FILES ${ICOM_MESSAGE_IDL})
add_library(icom::messages ALIAS icom_messages)
set_target_properties(icom_messages PROPERTIES EXPORT_NAME icom_messages)
install(TARGETS icom_messages EXPORT compageTargets)
install(DIRECTORY ./ DESTINATION "${CMAKE_INSTALL_DATADIR}/icom/msg" FILES_MATCHING PATTERN "*.idl")
