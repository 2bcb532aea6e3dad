#include "tools/cli_support.h"

#include <cstdio>
#include <filesystem>
#include <limits>
#include <opencv2/core/utility.hpp>
#include <sstream>
#include <thread>

#include "common/check.h"
#include "common/logging.h"
#include "common/process.h"
#include "common/progress.h"
#include "common/version.h"

namespace bbc {

std::string ShippedConfigPath(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path.empty() || (path.rfind("configs/", 0) != 0 && path.rfind("models/", 0) != 0) || fs::exists(path, ec)) return path;
  const std::string exe = ExecutablePath();
  if (exe.empty()) return path;
  const fs::path bin = fs::path(exe).parent_path();
  for (const fs::path& candidate : {bin / ".." / "share" / "bbcnet" / path, bin / ".." / ".." / path}) {
    if (fs::is_regular_file(candidate, ec)) return candidate.lexically_normal().string();
  }
  return path;
}

std::string ReleasedModelPath() {
  const std::string found = ShippedConfigPath(kReleasedModel);
  std::error_code ec;
  if (std::filesystem::is_regular_file(found, ec)) return found;
  BBC_THROW() << "--model not given, and the released model " << kReleasedModel
              << " is not here (looked in the working directory, the install's share/bbcnet/ and the source tree); "
              << "give --model model.onnx (bbc export writes one), see models/README.md";
}

CLI::Validator InRange(double lower, double upper, bool open) {
  const auto text = [](double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  };
  const std::string rule = upper == std::numeric_limits<double>::infinity()
                               ? std::string(open ? "> " : ">= ") + text(lower)
                               : std::string("in ") + (open ? "(" : "[") + text(lower) + ", " + text(upper) + "]";
  return CLI::Validator(
      [=](std::string& input) {
        double value = 0;
        const bool ok = CLI::detail::lexical_cast(input, value) && (open ? value > lower : value >= lower) && value <= upper;
        return ok ? std::string() : "must be " + rule + ", got " + input;
      },
      rule);
}
CLI::Validator Positive() { return InRange(0, std::numeric_limits<double>::infinity(), true); }
CLI::Validator NonNegative() { return InRange(0, std::numeric_limits<double>::infinity()); }
CLI::Validator UnitInterval() { return InRange(0, 1); }

void AddOverrideOption(CLI::App* cmd, const std::string& name, std::vector<std::string>& target, const std::string& help) {
  cmd->add_option(name, target, help)->type_name("KEY=VALUE")->expected(1)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

void AddEngineOption(CLI::App* cmd, std::string& target) {
  cmd->add_option("--engine", target, "Engine for model.onnx: auto (XNNPACK, else OpenCV DNN), xnnpack or opencv-dnn")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "xnnpack", "opencv-dnn"}));
}

CommandLine::CommandLine(const std::string& name, const std::string& description) : name_(name), app_(description, name) {
  ConfigureAllocator();
  app_.set_version_flag("--version", name + " " + BBC_VERSION_STRING);
  app_.require_subcommand(1);
  app_.fallthrough();
  // Bounded: pthreadpool hangs creating 100000 threads.
  app_.add_option("--threads", threads_, "Worker threads (0 = all cores, at most 1024)")->check(InRange(0, 1024));
  app_.add_flag("--quiet", quiet_, "No progress bars; warnings and errors only");
  app_.add_option("--log-level", log_level_, "trace, debug, info, warn, error, critical or off")->capture_default_str();
}

int CommandLine::Run(int argc, char** argv, void (*set_threads)(int)) {
  const char* name = name_.c_str();
  // The command is the first word that is not an option or its value: name an unknown one
  // (CLI11 would say "A subcommand is required").
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word == "--threads" || word == "--log-level") {
      ++i;
      continue;
    }
    if (word.empty() || word[0] == '-') continue;
    const auto commands = app_.get_subcommands([&](const CLI::App* c) { return c->check_name(word); });
    if (commands.empty()) {
      std::fprintf(stderr, "%s: error: unknown command '%s' (see %s --help)\n", name, word.c_str(), name);
      return 2;
    }
    break;
  }
  try {
    app_.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app_.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app_.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app_.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: error: %s (see %s --help)\n", name, e.what(), name);
    return e.get_exit_code() != 0 ? e.get_exit_code() : 2;
  }
  try {
    SetLogLevel(quiet_ && !app_.get_option("--log-level")->count() ? "warn" : log_level_);
    ProgressBar::SetQuiet(quiet_);
    const int workers = threads_ > 0 ? threads_ : static_cast<int>(std::thread::hardware_concurrency());
    cv::setNumThreads(workers);
    if (set_threads != nullptr) set_threads(workers);
    if (run_) run_();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", name, e.what());
    return 1;
  }
  return 0;
}

}  // namespace bbc
