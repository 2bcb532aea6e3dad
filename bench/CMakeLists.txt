# Every `bbc bench` (docs/design.md, "Benchmarks"): each returns its results as JSON; the CLI
# writes them (common/benchmark.h) and BENCHMARKS.md summarises them. Unit-tested with tiny
# workloads in tests/bench/.
bbc_add_library(NAME bbc_bench
  SRCS data_bench.cc net_bench.cc optimizer_bench.cc reference.cc slam_bench.cc synth_bench.cc
  HDRS benchmarks.h
  DEPS bbc_common
  PRIVATE_DEPS bbc_unseen bbc_mapping bbc_export bbc_slam bbc_runtime bbc_train bbc_data bbc_synth bbc_losses bbc_net
               opencv_imgproc)
if(BBC_RUNTIME_TORCHSCRIPT)
  target_link_libraries(bbc_bench PRIVATE bbc_runtime_torchscript)
  target_compile_definitions(bbc_bench PRIVATE BBC_RUNTIME_TORCHSCRIPT)
endif()
