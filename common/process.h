#pragma once

// Process-wide settings and measurements.

#include <string>
#include <vector>

namespace bbc {

// Keeps freed large blocks (up to 1 GiB) in the heap instead of returning them to the
// kernel; the process keeps its peak memory. On the VMs we measured, the page faults of
// fresh 1–2 MB image buffers cost more than the frame read itself (BENCHMARKS.md, "Data
// pipeline"); reusing heap memory removes them. Called by `bbc` at start-up; libraries
// embedding us may call it too.
void ConfigureAllocator();

// Peak resident set size (Linux VmHWM), MiB; −1 when unknown.
double PeakRssMiB();
// Current resident set size (Linux VmRSS), MiB; −1 when unknown. With ConfigureAllocator
// freed memory stays resident, so this is close to the peak of the process so far.
double CurrentRssMiB();
// Resets the peak to the current RSS (Linux ≥ 4.0, /proc/self/clear_refs).
void ResetPeakRss();

// This program's executable (/proc/self/exe, symlinks resolved); "" when unknown.
std::string ExecutablePath();

// Runs args[0] (a path) with `args`, no shell, and waits. Returns its exit code (128 + the
// signal when killed). Throws bbc::Error when it cannot be started. (Not the child's memory:
// Linux carries the parent's high-water mark into a spawned child's ru_maxrss over exec.)
int RunProcess(const std::vector<std::string>& args);

// While it lives, what the process writes to its standard error (file descriptor 2) goes to a
// temporary file instead; text() returns it (and ends the capture). For a library call that
// prints its own complaints to stderr (RPly, inside Open3D's PLY reader): what it said comes
// back only through our one error line. Process-wide: meant for calls made while no other
// thread of ours writes to stderr.
class StderrCapture {
 public:
  StderrCapture();
  ~StderrCapture();
  StderrCapture(const StderrCapture&) = delete;
  StderrCapture& operator=(const StderrCapture&) = delete;
  // Restores stderr and returns what was written meanwhile (one line, its control characters
  // replaced: fit for an error message).
  std::string text();

 private:
  int saved_ = -1;
  int file_ = -1;
  bool done_ = false;
};

}  // namespace bbc
