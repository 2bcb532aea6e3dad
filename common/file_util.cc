#include "common/file_util.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/check.h"

namespace fs = std::filesystem;

namespace bbc {

std::string UniqueSuffix() {
  static std::atomic<int> counter{0};
  return std::to_string(::getpid()) + "-" + std::to_string(counter++);
}

namespace {

// Whether `name` is `prefix` + "<pid>-<n>" of a process that no longer runs on this host (a
// write or a staging folder that a kill -9 left behind). A pid of another host that shares
// the folder would look dead too: the folders we write are per-machine run folders.
bool LeftByDeadProcess(const std::string& name, const std::string& prefix) {
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return false;
  const std::string rest = name.substr(prefix.size());
  const size_t dash = rest.find('-');
  if (dash == 0 || dash == std::string::npos || rest.find_first_not_of("0123456789-") != std::string::npos) return false;
  const long pid = std::stol(rest.substr(0, dash));
  if (pid <= 0 || pid == ::getpid()) return false;
  return ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
}

}  // namespace

int RemoveStaleLeftovers(const std::string& folder, const std::string& prefix) {
  std::error_code ec;
  int removed = 0;
  if (!fs::is_directory(folder, ec)) return 0;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (!LeftByDeadProcess(entry.path().filename().string(), prefix)) continue;
    fs::remove_all(entry.path(), ec);
    removed += !ec;
  }
  return removed;
}

void WriteFileAtomic(const std::string& path, const std::string& bytes) {
  const fs::path target(path);
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    BBC_THROW() << path << ": cannot write: folder '" << folder.string() << "' does not exist";
  }
  const std::string temp_prefix = "." + target.filename().string() + ".tmp-";
  RemoveStaleLeftovers(folder.string(), temp_prefix);
  const fs::path temp = folder / (temp_prefix + UniqueSuffix());
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) BBC_THROW() << path << ": cannot write: " << std::strerror(errno);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      out.close();
      fs::remove(temp, ec);
      BBC_THROW() << path << ": write failed: " << std::strerror(errno);
    }
  }
  fs::rename(temp, target, ec);
  if (ec) {
    fs::remove(temp, ec);
    BBC_THROW() << path << ": cannot rename into place: " << ec.message();
  }
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) BBC_THROW() << path << ": cannot open: " << std::strerror(errno);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void CreateDirectories(const std::string& path) {
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec || !fs::is_directory(path)) {
    BBC_THROW() << path << ": cannot create folder: "
                << (ec ? ec.message() : std::string("a file is in the way"));
  }
}

StagingDir::StagingDir(const std::string& final_path, bool replace)
    : final_path_(fs::path(final_path).lexically_normal().string()), replace_(replace) {
  while (final_path_.size() > 1 && final_path_.back() == '/') final_path_.pop_back();
  std::error_code ec;
  if (fs::exists(final_path_, ec) && !replace_) {
    BBC_THROW() << final_path_ << ": output folder exists (use --overwrite to replace it)";
  }
  if (fs::exists(final_path_, ec) && !fs::is_directory(final_path_, ec)) {
    BBC_THROW() << final_path_ << ": output path exists and is not a folder";
  }
  const fs::path parent = fs::path(final_path_).has_parent_path()
                              ? fs::path(final_path_).parent_path()
                              : fs::path(".");
  CreateDirectories(parent.string());
  // Leftovers of a killed run: its staging folders go; an old output it had moved aside
  // just before it died comes back when the output itself is missing (else it goes too).
  const std::string base = fs::path(final_path_).filename().string();
  RemoveStaleLeftovers(parent.string(), base + ".partial-");
  for (const auto& entry : fs::directory_iterator(parent, ec)) {
    if (!LeftByDeadProcess(entry.path().filename().string(), base + ".old-")) continue;
    if (!fs::exists(final_path_)) {
      fs::rename(entry.path(), final_path_, ec);
    } else {
      fs::remove_all(entry.path(), ec);
    }
  }
  if (fs::exists(final_path_, ec) && !replace_) {
    BBC_THROW() << final_path_ << ": output folder exists (use --overwrite to replace it)";
  }
  staging_path_ = final_path_ + ".partial-" + UniqueSuffix();
  CreateDirectories(staging_path_);
}

StagingDir::~StagingDir() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_path_, ec);
  }
}

void StagingDir::Commit() {
  BBC_CHECK(!committed_) << final_path_;
  std::error_code ec;
  std::string old_path;
  if (fs::exists(final_path_, ec)) {
    BBC_CHECK(replace_) << final_path_;
    old_path = final_path_ + ".old-" + UniqueSuffix();
    fs::rename(final_path_, old_path, ec);
    if (ec) BBC_THROW() << final_path_ << ": cannot move the old output aside: " << ec.message();
  }
  fs::rename(staging_path_, final_path_, ec);
  if (ec) {
    if (!old_path.empty()) fs::rename(old_path, final_path_, ec);
    BBC_THROW() << final_path_ << ": cannot move the new output into place: " << ec.message();
  }
  committed_ = true;
  if (!old_path.empty()) fs::remove_all(old_path, ec);
}

}  // namespace bbc
