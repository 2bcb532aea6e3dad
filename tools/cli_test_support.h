#pragma once

// What the command-line tests share (tools/*_test.cc): running the real `bbc` and `bbc-slam`
// binaries and reading what they print. Test-only, header-only.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "common/file_util.h"
#include "tests/support/test_support.h"

namespace bbc::cli_test {

struct Result {
  int code = -1;
  std::string out, err;
};

// Runs `tool` (bbc or bbc-slam) with `args`; with `kill_after_seconds`, SIGKILL after that
// long (coreutils timeout).
inline Result RunTool(const std::string& tool, const std::string& args, const std::string& kill_after_seconds = "") {
  // Per process: the command-line test binaries run side by side under ctest -j.
  const std::string dir = testing::TempDir(), id = std::to_string(getpid());
  const std::string out = dir + "/cli_stdout_" + id + ".txt", err = dir + "/cli_stderr_" + id + ".txt";
  const std::string killer = kill_after_seconds.empty() ? "" : "timeout -s KILL " + kill_after_seconds + " ";
  const std::string command = killer + tool + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(command.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile(out);
  r.err = ReadFile(err);
  // A crash is never a clean refusal: a test that only checks code != 0 must not pass on one.
  // (timeout's own exit 137 is how a requested kill shows up.)
  if (kill_after_seconds.empty() && (WIFSIGNALED(status) || r.code >= 128)) {
    ADD_FAILURE() << tool << " " << args << " died (status " << status << "): " << r.err;
  }
  return r;
}

inline Result RunBbc(const std::string& args, const std::string& kill_after_seconds = "") {
  return RunTool(BBC_TOOL_PATH, args, kill_after_seconds);
}

inline int Lines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

inline std::string Fresh(const std::string& name) { return testing_support::FreshDir("cli_" + name, true); }

// A classic-world TUM sequence of `frames` frames in dir/seqs/ (its path), and a freshly
// initialized tiny export in dir/model/ (model.onnx and model.pt): the SLAM tests' inputs.
inline std::string ClassicSequenceAndTinyModel(const std::string& dir, int frames) {
  const std::string source = BBC_SOURCE_DIR;
  EXPECT_EQ(RunBbc("--quiet synth --format tum --config " + source + "/configs/demo.yaml --set synth.domain.enabled=false "
                   "--set synth.scenes=1 --set synth.frames=" + std::to_string(frames) + " --set synth.val_every=0 --out " +
                   dir + "/seqs").code,
            0);
  EXPECT_EQ(RunBbc("--quiet export --config " + source + "/configs/tiny.yaml --out " + dir + "/model").code, 0);
  return dir + "/seqs/rgbd_dataset_freiburg3_synth_0000";
}

}  // namespace bbc::cli_test
