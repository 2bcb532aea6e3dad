# bbc_ros: the plug-in (plugin/) as a ROS 1 node (docs/ros.md), built when roscpp is found
# (cmake/BBCRos.cmake). It links BBCNet::plugin only, as a host would, plus roscpp.
if(NOT BBC_ROSCPP_FOUND)
  return()
endif()
add_executable(bbc_ros bbc_ros.cc)
target_link_libraries(bbc_ros PRIVATE bbc_plugin bbc_fusion bbc_runtime bbc_common opencv_imgproc PkgConfig::BBC_ROSCPP)
target_compile_options(bbc_ros PRIVATE -Wall -Wextra)
install(TARGETS bbc_ros RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# roslaunch finds the node by package: share/bbcnet/package.xml, and the executable (a link to
# bin/bbc_ros) beside the launch file. ROS_PACKAGE_PATH=<prefix>/share then makes
# `roslaunch bbcnet bbc_ros.launch` work (docs/ros.md).
install(FILES package.xml DESTINATION ${CMAKE_INSTALL_DATADIR}/bbcnet)
install(FILES bbc_ros.launch DESTINATION ${CMAKE_INSTALL_DATADIR}/bbcnet/ros)
install(CODE "file(CREATE_LINK ../../../${CMAKE_INSTALL_BINDIR}/bbc_ros
  \$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/bbcnet/ros/bbc_ros SYMBOLIC)")

if(BBC_BUILD_TESTS)
  # End to end against a rosmaster the test starts on the loopback (python3-rosmaster).
  find_program(BBC_ROSMASTER rosmaster)
  if(BBC_ROSMASTER)
    bbc_add_test(NAME ros/bbc_ros_test SRCS bbc_ros_test.cc DEPS bbc_data bbc_common opencv_imgproc PkgConfig::BBC_ROSCPP)
    target_compile_definitions(ros_bbc_ros_test PRIVATE BBC_ROSMASTER="${BBC_ROSMASTER}" BBC_ROS_NODE="$<TARGET_FILE:bbc_ros>")
    add_dependencies(ros_bbc_ros_test bbc_ros bbc)
  endif()
endif()
