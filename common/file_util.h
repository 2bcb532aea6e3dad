#pragma once

// File helpers that never leave half-written output behind: everything is written under a
// temporary name next to its destination and renamed into place when complete.

#include <string>
#include <vector>

namespace bbc {

// Writes `bytes` to `path` atomically (temporary file in the same folder, then rename).
// Throws bbc::Error naming the path when the folder is missing or not writable.
void WriteFileAtomic(const std::string& path, const std::string& bytes);
// Reads a whole file; throws bbc::Error naming the path.
std::string ReadFile(const std::string& path);

// Creates `path` and its parents; throws bbc::Error naming the path when impossible
// (for example when a parent is a regular file).
void CreateDirectories(const std::string& path);

// "<pid>-<n>", unique within this process and across processes: the suffix of every
// temporary name that RemoveStaleLeftovers recognizes.
std::string UniqueSuffix();

// A temporary file or folder that its writer holds: an exclusive advisory lock (flock) on it
// for the writer's lifetime. The kernel drops the lock when the process dies — also when it
// lingers as a zombie, and whatever PID it had — so a leftover is stale exactly when its lock
// can be taken (docs/reliability.md, "Leftovers"). Moving the held path keeps the lock.
class HeldPath {
 public:
  HeldPath() = default;
  // Creates `path` (a new file, or a new folder when `folder`) and holds it; it is created
  // under a name no leftover scan matches and renamed to `path` once locked. Throws bbc::Error
  // naming the path.
  HeldPath(const std::string& path, bool folder);
  // Holds an existing file or folder when nobody else does (else holds nothing: !held()).
  static HeldPath Existing(const std::string& path);
  ~HeldPath();
  HeldPath(HeldPath&& other) noexcept;
  HeldPath& operator=(HeldPath&& other) noexcept;
  HeldPath(const HeldPath&) = delete;
  HeldPath& operator=(const HeldPath&) = delete;

  bool held() const { return fd_ >= 0; }
  // The open descriptor (a file opened for reading and writing).
  int fd() const { return fd_; }
  // Lets go of the lock (the path stays).
  void Release();

 private:
  int fd_ = -1;
};

// One run at a time per output (docs/reliability.md, "Outputs"): an exclusive advisory lock
// (flock) on a file named by a hash of the output's resolved path in the machine's temporary
// folder (<tmp>/bbc-output-locks/, nothing beside the output), held for this object's life;
// the kernel drops it when the process dies. Throws bbc::Error naming the output when another
// live run holds it.
class OutputLock {
 public:
  explicit OutputLock(const std::string& output);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

 private:
  int fd_ = -1;
};

// Removes the entries of `folder` named `prefix` + "<pid>-<n>" that no process holds (what
// WriteFileAtomic, StagingDir and the checkpoint writer leave when killed); returns how many.
// They all call it.
int RemoveStaleLeftovers(const std::string& folder, const std::string& prefix);

// An input of a command, by the flag or config key that named it ("--sequence", "data.path").
struct NamedPath {
  std::string name;
  std::string path;
};
// Refuses, with one bbc::Error naming both, an output path that is, holds or lies inside one of
// `inputs`, after resolving symlinks and "..": an output never replaces, holds or writes into
// what a command reads (docs/reliability.md, "Outputs never touch inputs"). Empty input paths
// are skipped. Every command that writes calls it before doing anything.
void CheckOutputApartFromInputs(const std::string& out_name, const std::string& out, const std::vector<NamedPath>& inputs);

// The marker file StagingDir::Commit puts into every folder it moves into place: `--overwrite`
// replaces a folder only when it holds it (a folder this project wrote).
inline constexpr const char* kOutputMarker = ".bbc-output";

// An output folder built under a temporary sibling name ("<final>.partial-<pid>-<n>", held) and moved to
// its final name by Commit(). If Commit() is never reached (an exception, a crash), the
// destructor removes the partial folder and whatever stood at the final path before is left
// untouched. With `replace` an existing final folder is swapped out only at Commit(), and only
// when it is an output of this project (it holds kOutputMarker); anything else is refused,
// naming what it holds. Commit() checks again: a final folder that appeared during the run,
// lost its marker, or gained an entry it did not hold when the run started (the user wrote
// into it meanwhile) is not replaced: Commit() throws and the new output goes. The object
// holds the output's OutputLock: a second run into the same output is refused at once.
class StagingDir {
 public:
  // Throws bbc::Error when the final path exists and `replace` is false, or when the staging
  // folder cannot be created.
  StagingDir(const std::string& final_path, bool replace);
  ~StagingDir();
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;

  // The folder to write into now.
  const std::string& path() const { return staging_path_; }
  const std::string& final_path() const { return final_path_; }
  // Moves the staged folder into place.
  void Commit();

 private:
  std::string final_path_;
  std::string staging_path_;
  OutputLock lock_;
  // Held while this object lives: a live run's staging folder is never taken for a leftover.
  HeldPath staging_;
  // What the final folder held when the run started (paths relative to it), when it existed.
  std::vector<std::string> before_;
  bool existed_ = false;
  bool replace_ = false;
  bool committed_ = false;
};

}  // namespace bbc
