bbc_add_test(NAME tools/cli_test SRCS cli_test.cc DEPS bbc_common)
target_compile_definitions(tools_cli_test PRIVATE BBC_TOOL_PATH="$<TARGET_FILE:bbc>"
                                                  BBC_SLAM_TOOL_PATH="$<TARGET_FILE:bbc-slam>")
add_dependencies(tools_cli_test bbc bbc-slam)
