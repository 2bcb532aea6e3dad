#include "common/process.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>  // environ

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "common/check.h"

#include <malloc.h>

#include <filesystem>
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

std::string ExecutablePath() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : self.string();
}

int RunProcess(const std::vector<std::string>& args) {
  if (args.empty()) BBC_THROW() << "RunProcess: no program";
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) BBC_THROW() << args[0] << ": cannot start";
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) BBC_THROW() << args[0] << ": wait failed: " << std::strerror(errno);
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

StderrCapture::StderrCapture() {
  std::fflush(stderr);
  char name[] = "/tmp/bbc-stderr-XXXXXX";
  file_ = ::mkstemp(name);
  if (file_ < 0) return;
  ::unlink(name);
  saved_ = ::dup(2);
  if (saved_ < 0 || ::dup2(file_, 2) < 0) {
    if (saved_ >= 0) ::close(saved_);
    ::close(file_);
    saved_ = file_ = -1;
  }
}

std::string StderrCapture::text() {
  if (done_ || file_ < 0) return "";
  done_ = true;
  std::fflush(stderr);
  ::dup2(saved_, 2);
  ::close(saved_);
  std::string out;
  char buffer[4096];
  ::lseek(file_, 0, SEEK_SET);
  for (ssize_t n; (n = ::read(file_, buffer, sizeof(buffer))) > 0 && out.size() < 4096;) out.append(buffer, static_cast<size_t>(n));
  ::close(file_);
  for (char& c : out) {
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

StderrCapture::~StderrCapture() { text(); }

}  // namespace bbc
