#pragma once

// What the command-line tests share (tools/*_test.cc): running the real `bbc` and `bbc-slam`
// binaries and reading what they print. Test-only, header-only.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>

#include "common/file_util.h"
#include "tests/support/test_support.h"

namespace bbc::cli_test {

struct Result {
  int code = -1;
  std::string out, err;
};

// Runs `tool` (bbc or bbc-slam) with `args`; with `kill_after_seconds`, SIGKILL after that
// long (coreutils timeout).
// A name for one run's captured output: the command-line test binaries run side by side under
// ctest -j, and a test may run two commands at once.
inline std::string RunId() {
  static std::atomic<int> next{0};
  return std::to_string(getpid()) + "_" + std::to_string(next++);
}

inline Result RunTool(const std::string& tool, const std::string& args, const std::string& kill_after_seconds = "") {
  const std::string dir = testing::TempDir(), id = RunId();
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

// Runs `tool` with `args` and SIGKILLs it the moment `reached()` first holds (polled every
// millisecond: a step logged, a file appeared), so that where a kill lands depends on the
// run's progress, not on the machine's speed. `killed` says whether it was killed (false: it
// ended before the moment came).
struct KilledResult : Result {
  bool killed = false;
};
inline KilledResult RunToolKilledWhen(const std::string& tool, const std::string& args, const std::function<bool()>& reached) {
  const std::string dir = testing::TempDir(), id = RunId();
  const std::string out = dir + "/cli_stdout_" + id + ".txt", err = dir + "/cli_stderr_" + id + ".txt";
  const std::string command = "exec " + tool + " " + args + " >" + out + " 2>" + err;
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  KilledResult r;
  int status = 0;
  for (;;) {
    const pid_t done = waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (reached()) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      r.killed = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile(out);
  r.err = ReadFile(err);
  if (!r.killed && (WIFSIGNALED(status) || r.code >= 128)) ADD_FAILURE() << tool << " " << args << " died (status " << status << "): " << r.err;
  return r;
}
inline KilledResult RunBbcKilledWhen(const std::string& args, const std::function<bool()>& reached) {
  return RunToolKilledWhen(BBC_TOOL_PATH, args, reached);
}

// Lines of a text file (0 when it is missing).
inline int FileLines(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return 0;
  const std::string text = ReadFile(path);
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

// Whether an entry of `folder` (or of its subfolders when `recursive`) has `part` in its name.
inline bool AnyEntryNamed(const std::string& folder, const std::string& part, bool recursive = false) {
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec)) return false;
  if (recursive) {
    for (auto it = std::filesystem::recursive_directory_iterator(folder, ec); !ec && it != std::filesystem::recursive_directory_iterator();
         it.increment(ec)) {
      if (it->path().filename().string().find(part) != std::string::npos) return true;
    }
    return false;
  }
  for (const auto& e : std::filesystem::directory_iterator(folder, ec)) {
    if (e.path().filename().string().find(part) != std::string::npos) return true;
  }
  return false;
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
