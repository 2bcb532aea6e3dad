# Every `bbc bench` (docs/design.md, "Benchmarks"): each returns its results as JSON; the CLI
# writes them (common/benchmark.h) and BENCHMARKS.md summarises them. Unit-tested with tiny
# workloads in bench/bench_test.cc.
bbc_add_library(NAME bbc_bench
  SRCS data_bench.cc net_bench.cc optimizer_bench.cc reference.cc slam_bench.cc synth_bench.cc
  HDRS benchmarks.h
  DEPS bbc_common
  PRIVATE_DEPS bbc_unseen bbc_slam_app bbc_plugin bbc_export bbc_slam bbc_runtime bbc_train bbc_data bbc_synth bbc_losses bbc_net
               opencv_imgproc)
if(BBC_RUNTIME_TORCHSCRIPT)
  target_link_libraries(bbc_bench PRIVATE bbc_runtime_torchscript)
  target_compile_definitions(bbc_bench PRIVATE BBC_RUNTIME_TORCHSCRIPT)
endif()

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  bbc_add_test(NAME bench/bench_test SRCS bench_test.cc DEPS bbc_bench bbc_common)
  # DataBench runs `bbc data stats` for the streaming memory.
  add_dependencies(bench_bench_test bbc)
endif()
