#pragma once

// What the two executables share (bbc, and bbc-slam without LibTorch): option checks with
// short messages, --set style overrides, and the command-line driver (global flags, one
// error line, exit codes).

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace bbc {

// Numeric option checks with short messages: CLI11's PositiveNumber / NonNegativeNumber print
// the double's 309-digit maximum as their bound, and CLI::Range lets NaN through (both of its
// comparisons are false). `open` excludes the lower bound.
CLI::Validator InRange(double lower, double upper, bool open = false);
CLI::Validator Positive();
CLI::Validator NonNegative();
CLI::Validator UnitInterval();

// A repeatable "KEY=VALUE" config override option (--set, --train-set).
void AddOverrideOption(CLI::App* cmd, const std::string& name, std::vector<std::string>& target, const std::string& help);

// --engine: the runtime's engine for ONNX models (Predictor::Open): auto, xnnpack or opencv-dnn.
void AddEngineOption(CLI::App* cmd, std::string& target);

// A shipped config named relative to the repository ("configs/slam.yaml", every command's
// default --config) that is not there from the working directory: the one installed beside
// the executable (<prefix>/share/bbcnet/configs/, the install's) or in the source tree of a
// build tree's executable (<build>/tools/ → <source>/configs/). Any other path, and one that
// exists as given, is returned as it is (a missing file is then the loader's one-line error).
std::string ShippedConfigPath(const std::string& path);

// The released model (models/README.md, its card): what `slam`, `infer` use when --model is
// not given.
inline constexpr const char* kReleasedModel = "models/bbcnet_randomized.onnx";
// Its training checkpoint (train.init for fine-tuning; it carries the training config that
// bbc eval --transfer needs for the held-out rooms).
inline constexpr const char* kReleasedCheckpoint = "models/bbcnet_randomized_checkpoint.pt";
// kReleasedModel found as ShippedConfigPath finds a config (the working directory, the
// install's share/bbcnet/, the build's source tree); throws one bbc::Error naming where it
// looked when it is nowhere.
std::string ReleasedModelPath();

// An executable's command line: --threads, --quiet, --log-level and --version, subcommands
// registered on app() whose callbacks set run(); Run() parses, names an unknown command,
// sets the thread counts (OpenCV, and `set_threads` when given) and runs. Errors are one line
// "<name>: error: …" on stderr: exit 1, or CLI11's code (>= 2) for command-line errors.
class CommandLine {
 public:
  CommandLine(const std::string& name, const std::string& description);
  CLI::App& app() { return app_; }
  std::function<void()>& run() { return run_; }
  int Run(int argc, char** argv, void (*set_threads)(int) = nullptr);

 private:
  std::string name_;
  CLI::App app_;
  std::function<void()> run_;
  int threads_ = 0;
  bool quiet_ = false;
  std::string log_level_ = "info";
};

}  // namespace bbc
