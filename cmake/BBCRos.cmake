# ROS 1 from Debian 12's packages (librosbag-storage-dev, libsensor-msgs-dev, libtf2-msgs-dev,
# libgeometry-msgs-dev; docs/formats.md "rosbag"): the bag reader in data/ and the node in
# ros/. Debian's rosbag_storage.pc names a pluginlib .pc that Debian does not ship, so the
# pieces are found one by one. Sets BBC_ROSBAG_FOUND, BBC_ROSBAG_INCLUDE_DIRS and
# BBC_ROSBAG_LIBRARIES (and BBC_ROSCPP_FOUND with PkgConfig::BBC_ROSCPP for the node).
option(BBC_ROS "Build the ROS bag reader (data.kind rosbag) and the bbc_ros node when ROS 1 is installed" ON)
set(BBC_ROSBAG_FOUND OFF)
set(BBC_ROSCPP_FOUND OFF)
if(BBC_ROS)
  find_path(BBC_ROSBAG_INCLUDE rosbag/bag.h)
  find_path(BBC_SENSOR_MSGS_INCLUDE sensor_msgs/Image.h)
  find_path(BBC_TF2_MSGS_INCLUDE tf2_msgs/TFMessage.h)
  find_path(BBC_PLUGINLIB_INCLUDE pluginlib/class_loader.hpp PATH_SUFFIXES pluginlib)
  find_path(BBC_CLASS_LOADER_INCLUDE class_loader/multi_library_class_loader.hpp PATH_SUFFIXES class_loader)
  find_path(BBC_RCUTILS_INCLUDE rcutils/types.h PATH_SUFFIXES rcutils)
  find_path(BBC_RCPPUTILS_INCLUDE rcpputils/shared_library.hpp PATH_SUFFIXES rcpputils)
  find_path(BBC_AMENT_INDEX_INCLUDE ament_index_cpp/get_package_prefix.hpp PATH_SUFFIXES ament_index_cpp)
  find_library(BBC_ROSBAG_STORAGE_LIB rosbag_storage)
  find_library(BBC_ROSTIME_LIB rostime)
  find_library(BBC_ROSCPP_SERIALIZATION_LIB roscpp_serialization)
  find_library(BBC_CONSOLE_BRIDGE_LIB console_bridge)
  find_library(BBC_ROSLZ4_LIB roslz4)
  find_library(BBC_BOOST_FILESYSTEM_LIB boost_filesystem)
  set(parts BBC_ROSBAG_INCLUDE BBC_SENSOR_MSGS_INCLUDE BBC_TF2_MSGS_INCLUDE BBC_PLUGINLIB_INCLUDE
      BBC_CLASS_LOADER_INCLUDE BBC_RCUTILS_INCLUDE BBC_RCPPUTILS_INCLUDE BBC_AMENT_INDEX_INCLUDE
      BBC_ROSBAG_STORAGE_LIB BBC_ROSTIME_LIB BBC_ROSCPP_SERIALIZATION_LIB BBC_CONSOLE_BRIDGE_LIB
      BBC_ROSLZ4_LIB BBC_BOOST_FILESYSTEM_LIB)
  set(missing "")
  foreach(p ${parts})
    if(NOT ${p})
      list(APPEND missing ${p})
    endif()
  endforeach()
  if(missing)
    message(STATUS "ROS 1 bag support off (not found: ${missing}); scripts/packages.txt lists the packages")
  else()
    set(BBC_ROSBAG_FOUND ON)
    set(BBC_ROSBAG_INCLUDE_DIRS ${BBC_ROSBAG_INCLUDE} ${BBC_SENSOR_MSGS_INCLUDE} ${BBC_TF2_MSGS_INCLUDE}
        ${BBC_PLUGINLIB_INCLUDE} ${BBC_CLASS_LOADER_INCLUDE} ${BBC_RCUTILS_INCLUDE} ${BBC_RCPPUTILS_INCLUDE}
        ${BBC_AMENT_INDEX_INCLUDE})
    list(REMOVE_DUPLICATES BBC_ROSBAG_INCLUDE_DIRS)
    set(BBC_ROSBAG_LIBRARIES ${BBC_ROSBAG_STORAGE_LIB} ${BBC_ROSCPP_SERIALIZATION_LIB} ${BBC_ROSTIME_LIB}
        ${BBC_CONSOLE_BRIDGE_LIB} ${BBC_ROSLZ4_LIB} ${BBC_BOOST_FILESYSTEM_LIB})
    message(STATUS "ROS 1 bag support on (data.kind rosbag)")
    # The node (ros/): roscpp's own .pc is complete.
    pkg_check_modules(BBC_ROSCPP QUIET IMPORTED_TARGET roscpp)
    if(BBC_ROSCPP_FOUND)
      message(STATUS "ROS 1 node bbc_ros on")
    endif()
  endif()
endif()
