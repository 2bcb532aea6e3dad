#include "common/file_util.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cerrno>
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <functional>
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

HeldPath::HeldPath(const std::string& path, bool folder) {
#ifdef O_TMPFILE
  if (!folder) {
    // A file without a name, locked, then linked at `path`: it appears already held, and a
    // writer killed before the link leaves nothing. Where the file system has no O_TMPFILE
    // (or /proc is missing) the named way below is taken.
    const fs::path parent = fs::path(path).has_parent_path() ? fs::path(path).parent_path() : fs::path(".");
    fd_ = ::open(parent.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0666);
    if (fd_ >= 0) {
      const std::string self = "/proc/self/fd/" + std::to_string(fd_);
      if (::flock(fd_, LOCK_EX) == 0 && ::linkat(AT_FDCWD, self.c_str(), AT_FDCWD, path.c_str(), AT_SYMLINK_FOLLOW) == 0) {
        return;
      }
      const int error = errno;
      Release();
      if (error == EEXIST) BBC_THROW() << path << ": cannot write: " << std::strerror(error);
    }
  }
#endif
  // Created under a name that no leftover scan takes while it may still be locked (the
  // suffix is "<pid>-<n>.new": see IsStaleLeftover), locked, then renamed: a scan never sees
  // the path unlocked while its writer lives.
  const std::string creating = path + ".new";
  if (folder) {
    if (::mkdir(creating.c_str(), 0777) != 0) BBC_THROW() << path << ": cannot create folder: " << std::strerror(errno);
    fd_ = ::open(creating.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  } else {
    fd_ = ::open(creating.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  }
  if (fd_ < 0 || ::flock(fd_, LOCK_EX) != 0 || ::rename(creating.c_str(), path.c_str()) != 0) {
    const int error = errno;
    Release();
    std::error_code ec;
    fs::remove_all(creating, ec);
    BBC_THROW() << path << ": cannot write: " << std::strerror(error);
  }
}

HeldPath HeldPath::Existing(const std::string& path) {
  HeldPath h;
  h.fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (h.fd_ >= 0 && ::flock(h.fd_, LOCK_EX | LOCK_NB) != 0) h.Release();
  return h;
}

HeldPath::~HeldPath() { Release(); }

HeldPath::HeldPath(HeldPath&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }

HeldPath& HeldPath::operator=(HeldPath&& other) noexcept {
  if (this != &other) {
    Release();
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

void HeldPath::Release() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

namespace {

// Whether `entry` is named `prefix` + "<pid>-<n>" (a temporary name of ours) and nobody holds
// it: its writer died (a kill -9 left it behind) or it predates the locks. Whether the PID
// runs says nothing: a killed writer can linger as a zombie, and PIDs are reused.
// A "<pid>-<n>.new" entry is a path its writer had created but not yet locked and renamed
// (HeldPath: a window of microseconds), or one a writer killed in that window left. It is
// stale once nobody holds it and it is older than this.
constexpr auto kCreatingGrace = std::chrono::seconds(60);

bool IsStaleLeftover(const fs::path& entry, const std::string& prefix) {
  const std::string name = entry.filename().string();
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return false;
  std::string rest = name.substr(prefix.size());
  const bool creating = rest.size() > 4 && rest.compare(rest.size() - 4, 4, ".new") == 0;
  if (creating) rest.resize(rest.size() - 4);
  const size_t dash = rest.find('-');
  if (dash == 0 || dash == std::string::npos || rest.find_first_not_of("0123456789-") != std::string::npos) return false;
  if (creating) {
    std::error_code ec;
    const auto written = fs::last_write_time(entry, ec);
    if (ec || fs::file_time_type::clock::now() - written < kCreatingGrace) return false;
  }
  return HeldPath::Existing(entry.string()).held();
}

}  // namespace

int RemoveStaleLeftovers(const std::string& folder, const std::string& prefix) {
  std::error_code ec;
  int removed = 0;
  if (!fs::is_directory(folder, ec)) return 0;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (!IsStaleLeftover(entry.path(), prefix)) continue;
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
  // Held until it is in place: a concurrent writer of the same folder leaves it alone.
  HeldPath held(temp.string(), /*folder=*/false);
  for (size_t done = 0; done < bytes.size();) {
    const ssize_t n = ::write(held.fd(), bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int error = errno;
      fs::remove(temp, ec);
      BBC_THROW() << path << ": write failed: " << std::strerror(error);
    }
    done += static_cast<size_t>(n);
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

namespace {

// The path with symlinks resolved and "." / ".." removed, as far as it exists.
fs::path Resolved(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  if (ec) p = fs::absolute(path).lexically_normal();
  return p;
}

// Whether `inner` is `outer` or lies below it (both resolved).
bool Within(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i) {
    if (o->empty()) continue;  // a trailing separator
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

}  // namespace

void CheckOutputApartFromInputs(const std::string& out_name, const std::string& out, const std::vector<NamedPath>& inputs) {
  const fs::path o = Resolved(out);
  for (const NamedPath& input : inputs) {
    if (input.path.empty()) continue;
    const fs::path i = Resolved(input.path);
    const char* relation = nullptr;
    if (i == o) {
      relation = "is";
    } else if (Within(i, o)) {
      relation = "holds";
    } else if (Within(o, i)) {
      relation = "lies inside";
    }
    if (relation != nullptr) {
      BBC_THROW() << out_name << " " << out << ": " << relation << " the input " << input.name << " " << input.path
                  << " (an output never replaces, holds or writes into an input; choose another " << out_name << ")";
    }
  }
}

OutputLock::OutputLock(const std::string& output) {
  std::error_code ec;
  fs::path out = fs::weakly_canonical(fs::absolute(output, ec), ec);
  if (ec) out = fs::absolute(output).lexically_normal();
  std::string key = out.string();
  while (key.size() > 1 && key.back() == '/') key.pop_back();
  // In the machine's temporary folder, by the output's resolved path: nothing beside the output.
  const fs::path folder = fs::temp_directory_path() / "bbc-output-locks";
  fs::create_directories(folder, ec);
  ::chmod(folder.c_str(), 01777);  // every user's runs (a sticky folder, as /tmp)
  char name[32];
  std::snprintf(name, sizeof(name), "%016zx.lock", std::hash<std::string>()(key));
  const fs::path lock = folder / name;
  fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd_ < 0) BBC_THROW() << key << ": cannot create its lock " << lock.string() << ": " << std::strerror(errno);
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    fd_ = -1;
    BBC_THROW() << key << ": another bbc run is writing this output now; wait for it to end or choose another folder";
  }
}

OutputLock::~OutputLock() {
  if (fd_ >= 0) ::close(fd_);
}

namespace {

// Every path below `folder`, relative to it, sorted.
std::vector<std::string> Listing(const fs::path& folder) {
  std::vector<std::string> out;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(folder, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    out.push_back(fs::relative(it->path(), folder, ec).string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

StagingDir::StagingDir(const std::string& final_path, bool replace)
    : final_path_(fs::path(final_path).lexically_normal().string()), lock_(final_path_), replace_(replace) {
  while (final_path_.size() > 1 && final_path_.back() == '/') final_path_.pop_back();
  std::error_code ec;
  // A symbolic link at the output's place cannot be replaced by a folder (the move at the end
  // would fail after the whole run): refused now, naming where it points.
  if (fs::is_symlink(final_path_, ec)) {
    BBC_THROW() << final_path_ << ": a symbolic link (to " << fs::read_symlink(final_path_, ec).string()
                << "); give the output folder itself";
  }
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
    if (!IsStaleLeftover(entry.path(), base + ".old-")) continue;
    if (!fs::exists(final_path_)) {
      fs::rename(entry.path(), final_path_, ec);
    } else {
      fs::remove_all(entry.path(), ec);
    }
  }
  if (fs::exists(final_path_, ec) && !replace_) {
    BBC_THROW() << final_path_ << ": output folder exists (use --overwrite to replace it)";
  }
  // --overwrite replaces our own output only, never a folder of the user's.
  // (An empty folder holds nothing to lose.)
  if (fs::is_directory(final_path_, ec) && !fs::exists(fs::path(final_path_) / kOutputMarker, ec)) {
    std::string example;
    for (const auto& entry : fs::directory_iterator(final_path_, ec)) {
      if (example.empty() || entry.path().filename().string() < example) {
        example = entry.path().filename().string() + (entry.is_directory(ec) ? "/" : "");
      }
    }
    if (!example.empty()) {
      BBC_THROW() << final_path_ << ": --overwrite replaces only an output of bbc, and this folder holds what bbc did not "
                  << "write ('" << example << "', no " << kOutputMarker
                  << "); remove it yourself or choose another output folder";
    }
  }
  staging_path_ = final_path_ + ".partial-" + UniqueSuffix();
  staging_ = HeldPath(staging_path_, /*folder=*/true);
  existed_ = fs::is_directory(final_path_, ec);
  if (existed_) before_ = Listing(final_path_);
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
  WriteFileAtomic(staging_path_ + "/" + kOutputMarker, "written by bbc; --overwrite may replace this folder\n");
  std::string old_path;
  HeldPath old_held;  // the old output while it is moved aside
  if (fs::exists(final_path_, ec)) {
    // The rule holds at the moment of the move, not only at the start: the user may have
    // made the folder, or written into it, while the run ran.
    if (!existed_ || !replace_) {
      BBC_THROW() << final_path_ << ": the output folder appeared while this run was running; it is left as it is and "
                  << "this run's output is not written (choose another output folder)";
    }
    const std::vector<std::string> now = Listing(final_path_);
    std::string added;
    for (const std::string& p : now) {
      if (!std::binary_search(before_.begin(), before_.end(), p)) {
        added = p;
        break;
      }
    }
    const bool had_marker = std::binary_search(before_.begin(), before_.end(), std::string(kOutputMarker));
    if ((had_marker && !fs::exists(fs::path(final_path_) / kOutputMarker, ec)) || !added.empty()) {
      BBC_THROW() << final_path_ << ": the output folder changed while this run was running ("
                  << (added.empty() ? std::string("its ") + kOutputMarker + " is gone" : "'" + added + "' appeared")
                  << "); it is left as it is and this run's output is not written";
    }
    // One atomic swap where the file system has it (renameat2 RENAME_EXCHANGE): there is no
    // moment without the output folder, so a kill leaves the old output or the new one in
    // place, and the old one, now at the staging name, is a leftover the next run removes.
    old_held = HeldPath::Existing(final_path_);
    if (::renameat2(AT_FDCWD, staging_path_.c_str(), AT_FDCWD, final_path_.c_str(), RENAME_EXCHANGE) == 0) {
      committed_ = true;
      fs::remove_all(staging_path_, ec);
      return;
    }
    // Else (EINVAL: not supported there) moved aside, then into place: a kill in between
    // leaves the old output at .old-…, which the next run puts back (the constructor).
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
