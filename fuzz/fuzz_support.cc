#include "fuzz/fuzz_support.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "data/dataset.h"
#include "data/synth_dataset.h"

namespace fs = std::filesystem;

namespace bbc::fuzz {

namespace {

struct Scratch {
  std::string path;
  Scratch() {
    const char* tmp = std::getenv("TMPDIR");
    path = std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/bbc-fuzz-" + std::to_string(getpid());
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::string Resolve(const std::string& folder, const std::string& pattern) {
  const size_t star = pattern.find("/*");
  if (star == std::string::npos) return pattern;
  const std::string dir = pattern.substr(0, star), ext = pattern.substr(star + 2);
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(folder + "/" + dir)) {
    const std::string name = entry.path().filename().string();
    if (name.size() >= ext.size() && name.compare(name.size() - ext.size(), ext.size(), ext) == 0) names.push_back(name);
  }
  if (names.empty()) FailWithMessage("fuzz setup: no " + pattern + " in " + folder);
  std::sort(names.begin(), names.end());
  return dir + "/" + names.front();
}

}  // namespace

void FailWithMessage(const std::string& what) {
  std::cerr << "FUZZ FINDING: " << what << std::endl;
  std::abort();
}

bool IsOneLine(const std::string& message) {
  return !message.empty() && message.find('\n') == std::string::npos;
}

const std::string& ScratchDir() {
  static Scratch scratch;
  return scratch.path;
}

void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) FailWithMessage("fuzz setup: cannot write " + path);
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) FailWithMessage("fuzz setup: cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteSeedsIntoEmptyCorpora(int argc, char** argv, const std::vector<std::string>& seeds) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    std::error_code ec;
    if (arg.empty() || arg[0] == '-' || !fs::is_directory(arg, ec) || !fs::is_empty(arg, ec)) continue;
    for (size_t k = 0; k < seeds.size(); ++k) WriteFile(arg + "/seed-" + std::to_string(k), seeds[k]);
  }
}

DatasetUnderFuzz::DatasetUnderFuzz(const std::string& kind, const std::string& open_path,
                                   const std::vector<std::string>& files, const std::string& split)
    : kind_(kind), open_path_(open_path), split_(split) {
  folder_ = ScratchDir() + "/" + kind;
  synth::SynthOptions options;
  options.scenes = 1;
  options.frames = 3;
  options.width = 32;
  options.height = 24;
  options.format_scale = 0.1;
  options.val_every = 0;
  options.min_objects = 2;
  options.max_objects = 3;
  synth::WriteSynthFormat(kind, options, folder_, /*overwrite=*/true);
  for (const std::string& pattern : files) {
    files_.push_back(Resolve(folder_, pattern));
    originals_.push_back(ReadFile(folder_ + "/" + files_.back()));
  }
}

std::vector<std::string> DatasetUnderFuzz::Seeds() const {
  std::vector<std::string> seeds;
  for (size_t i = 0; i < files_.size(); ++i) seeds.push_back(std::string(1, static_cast<char>(i)) + originals_[i]);
  return seeds;
}

void DatasetUnderFuzz::Run(const uint8_t* data, size_t size) {
  if (size == 0) return;
  if (replaced_ >= 0) WriteFile(folder_ + "/" + files_[replaced_], originals_[replaced_]);
  replaced_ = data[0] % files_.size();
  WriteFile(folder_ + "/" + files_[replaced_], std::string(reinterpret_cast<const char*>(data + 1), size - 1));
  ExpectCleanError([&] {
    DatasetOptions options;
    options.kind = kind_;
    options.path = open_path_.empty() ? folder_ : folder_ + "/" + open_path_;
    options.split = split_;
    const auto dataset = OpenDataset(options);
    for (size_t i = 0; i < dataset->size(); ++i) dataset->Get(i);
    dataset->Identity();
  });
}

}  // namespace bbc::fuzz
