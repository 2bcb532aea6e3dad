#pragma once

#include <chrono>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace bbc {

// Wall-clock stopwatch on the steady clock.
class Timer {
 public:
  Timer() : start_(std::chrono::steady_clock::now()) {}
  void Restart() { start_ = std::chrono::steady_clock::now(); }
  double ElapsedSeconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  double ElapsedMs() const { return 1e3 * ElapsedSeconds(); }

 private:
  std::chrono::steady_clock::time_point start_;
};

// Seconds per named stage, summed; stages keep the order they were first added in. Safe to
// add from several threads (a SLAM run times its worker thread's network too).
class StageTimes {
 public:
  void Add(const std::string& stage, double seconds) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!seconds_.count(stage)) order_.push_back(stage);
    seconds_[stage] += seconds;
  }
  std::vector<std::pair<std::string, double>> Totals() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::pair<std::string, double>> out;
    for (const std::string& s : order_) out.emplace_back(s, seconds_.at(s));
    return out;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<std::string> order_;
  std::map<std::string, double> seconds_;
};

}  // namespace bbc
