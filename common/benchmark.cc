#include "common/benchmark.h"

#include <unistd.h>

#include <ctime>
#include <filesystem>
#include <fstream>
#include <opencv2/core/version.hpp>
#include <thread>

#include "common/check.h"
#include "common/file_util.h"
#include "common/json_io.h"
#include "common/version.h"

namespace bbc {

Json MachineInfo() {
  Json info;
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line)) {
    if (line.rfind("model name", 0) == 0) {
      info["cpu"] = line.substr(line.find(':') + 2);
      break;
    }
  }
  info["logical_cores"] = std::thread::hardware_concurrency();
  const long pages = ::sysconf(_SC_PHYS_PAGES), page_size = ::sysconf(_SC_PAGE_SIZE);
  info["memory_gib"] = static_cast<double>(pages) * page_size / (1024.0 * 1024.0 * 1024.0);
  info["opencv"] = CV_VERSION;
  info["compiler"] = __VERSION__;
  info["bbcnet"] = BBC_VERSION_STRING;
  char date[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof(date), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  info["date"] = date;
  return info;
}

void CheckBenchmarkFileReplaceable(const std::string& path, const std::string& name) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return;
  bool ours = false;
  if (std::filesystem::is_regular_file(path, ec)) {
    try {
      const Json old = ReadJsonFile(path);
      ours = old.is_object() && old.contains("benchmark") && old["benchmark"] == name;
    } catch (const std::exception&) {
      ours = false;
    }
  }
  if (!ours) {
    BBC_THROW() << "--out " << path << ": exists and is not a result of bbc bench " << name
                << " (a benchmark replaces only its own result file); choose another --out";
  }
}

void WriteBenchmarkFile(const std::string& path, const std::string& name, const Json& results) {
  CheckBenchmarkFileReplaceable(path, name);
  const std::filesystem::path p(path);
  if (p.has_parent_path()) CreateDirectories(p.parent_path().string());
  WriteJsonFile(path, {{"benchmark", name}, {"machine", MachineInfo()}, {"results", results}});
}

}  // namespace bbc
