# The commands without LibTorch (slam, infer, the CLI driver): one library for both executables.
add_library(bbc_tools_slam STATIC cli_support.cc infer.cc slam_run.cc)
target_link_libraries(bbc_tools_slam PUBLIC bbc_slam_app bbc_plugin bbc_runtime bbc_data bbc_imageio bbc_common CLI11::CLI11
                      PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(bbc_tools_slam PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(bbc_tools_slam PRIVATE -Wall -Wextra)

add_executable(bbc bbc.cc ablate_command.cc demo.cc net_tools.cc)
target_link_libraries(bbc PRIVATE bbc_tools_slam bbc_bench bbc_unseen bbc_slam_app bbc_plugin bbc_export bbc_slam bbc_runtime bbc_train bbc_data bbc_losses bbc_net bbc_common CLI11::CLI11 opencv_core opencv_imgproc)
target_include_directories(bbc PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(bbc PRIVATE -Wall -Wextra)
if(BBC_RUNTIME_TORCHSCRIPT)
  target_link_libraries(bbc PRIVATE bbc_runtime_torchscript)
  target_compile_definitions(bbc PRIVATE BBC_RUNTIME_TORCHSCRIPT)
endif()
install(TARGETS bbc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# bbc-slam: links no LibTorch (tools/cli_test.cc checks its libraries).
add_executable(bbc-slam bbc_slam.cc)
target_link_libraries(bbc-slam PRIVATE bbc_tools_slam)
target_compile_options(bbc-slam PRIVATE -Wall -Wextra)
install(TARGETS bbc-slam RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  # They run the real binaries (tools/cli_test_support.h), one test binary per command family.
  foreach(test cli_test net_tools_test infer_test slam_run_test)
    bbc_add_test(NAME tools/${test} SRCS ${test}.cc DEPS bbc_imageio bbc_common)
    target_compile_definitions(tools_${test} PRIVATE BBC_TOOL_PATH="$<TARGET_FILE:bbc>"
                                                     BBC_SLAM_TOOL_PATH="$<TARGET_FILE:bbc-slam>")
    add_dependencies(tools_${test} bbc bbc-slam)
  endforeach()
endif()
