#include "common/process.h"

#include <malloc.h>

#include <fstream>
#include <limits>
#include <string>

namespace bbc {

void ConfigureAllocator() {
  // Blocks up to 1 GiB come from the heap (a batch-8 full-resolution activation of the
  // paper network is ~400 MB), and freed memory is not trimmed back to the kernel.
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max());
}

namespace {

// A "Vm…:" line of /proc/self/status, MiB; −1 when unknown.
double StatusMiB(const std::string& key) {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind(key, 0) == 0) return std::stod(line.substr(key.size())) / 1024.0;
  }
  return -1.0;
}

}  // namespace

double PeakRssMiB() { return StatusMiB("VmHWM:"); }

double CurrentRssMiB() { return StatusMiB("VmRSS:"); }

void ResetPeakRss() { std::ofstream("/proc/self/clear_refs") << "5"; }

}  // namespace bbc
