// libFuzzer target: the YAML config of every command (common/config.h, train/project_config.h).
// data[0] even: the rest is a whole config file; odd: each line is one --set KEY=VALUE
// override applied to the default config.

#include <sstream>

#include "common/config.h"
#include "fuzz/fuzz_support.h"
#include "train/project_config.h"

namespace {
std::string default_yaml;
}

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  bbc::ProjectConfig config;
  default_yaml = bbc::OptionsToYaml(config);
  bbc::fuzz::WriteSeedsIntoEmptyCorpora(
      *argc, *argv,
      {std::string(1, '\0') + default_yaml, std::string(1, '\0') + "net:\n  num_bases: 4\ntrain:\n  steps: 10\n",
       std::string(1, '\1') + "net.num_bases=8\ntrain.lr=1e-3\ndata.kind=tum\n",
       std::string(1, '\1') + "sparse.points=[1, 2]\n"});
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  bbc::fuzz::ExpectCleanError([&] {
    bbc::ProjectConfig config;
    if (data[0] % 2 == 0) {
      bbc::LoadOptionsFromText(text, "fuzz.yaml", {}, config);
    } else {
      std::vector<std::string> overrides;
      std::istringstream lines(text);
      for (std::string line; std::getline(lines, line);) overrides.push_back(line);
      bbc::LoadOptionsFromText(default_yaml, "default.yaml", overrides, config);
    }
    const std::string invalid = config.Validate();
    if (!invalid.empty()) throw bbc::Error(invalid);
    // What every command does next with a loaded config: write it back (run folders, checkpoints).
    bbc::OptionsToYaml(config);
  });
  return 0;
}
