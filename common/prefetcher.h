#pragma once

// Builds items in order on worker threads ahead of the consumer: the trainer's batch loader
// (train/trainer.cc) and anything else that reads ahead. Torch-free and header-only, so the
// thread sanitizer build tests it without LibTorch (common/prefetcher_test.cc,
// docs/reliability.md).

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <map>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "common/timer.h"

namespace bbc {

// Builds items 0 … count − 1 on `workers` threads (0: on the caller's thread, in Next), at
// most `workers + 1` ahead of the consumer. `make(i)` builds item i and must be deterministic
// in i, so the items do not depend on the worker count. An exception from make(i) reaches
// the Next() that would have returned item i. The destructor stops the workers and waits for
// the items being built.
template <class T>
class Prefetcher {
 public:
  Prefetcher(int64_t count, int workers, std::function<T(int64_t)> make)
      : count_(count), make_(std::move(make)), ahead_(workers + 1) {
    for (int w = 0; w < workers; ++w) threads_.emplace_back([this] { Work(); });
  }
  ~Prefetcher() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    space_.notify_all();
    for (std::thread& t : threads_) t.join();
  }
  Prefetcher(const Prefetcher&) = delete;
  Prefetcher& operator=(const Prefetcher&) = delete;

  // Item `i` in order; false at the end. Seconds spent waiting are added to *wait_s.
  bool Next(T* item, double* wait_s = nullptr) {
    if (next_to_return_ >= count_) return false;
    const int64_t i = next_to_return_;
    if (threads_.empty()) {
      *item = make_(i);
      ++next_to_return_;
      return true;
    }
    Timer timer;
    std::unique_lock<std::mutex> lock(mutex_);
    ready_.wait(lock, [&] { return done_.count(i) || errors_.count(i); });
    if (wait_s != nullptr) *wait_s += timer.ElapsedSeconds();
    if (errors_.count(i)) std::rethrow_exception(errors_[i]);
    *item = std::move(done_[i]);
    done_.erase(i);
    ++next_to_return_;
    lock.unlock();
    space_.notify_all();
    return true;
  }

 private:
  void Work() {
    while (true) {
      int64_t i;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        space_.wait(lock, [&] { return stop_ || (next_to_make_ < count_ && next_to_make_ < next_to_return_ + ahead_); });
        if (stop_) return;
        i = next_to_make_++;
      }
      T item;
      std::exception_ptr error;
      try {
        item = make_(i);
      } catch (...) {
        error = std::current_exception();
      }
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (error) {
          errors_[i] = error;
        } else {
          done_[i] = std::move(item);
        }
      }
      ready_.notify_all();
    }
  }

  const int64_t count_;
  std::function<T(int64_t)> make_;
  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable ready_, space_;
  std::map<int64_t, T> done_;
  std::map<int64_t, std::exception_ptr> errors_;
  int64_t next_to_make_ = 0, next_to_return_ = 0;
  const int64_t ahead_;
  bool stop_ = false;
};

}  // namespace bbc
