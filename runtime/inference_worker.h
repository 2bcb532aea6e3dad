#pragma once

// Runs a Predictor on its own thread so that the SLAM front end never waits for the network:
// keyframes are submitted into a bounded queue and their BasisDepth collected by id.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "runtime/predictor.h"

namespace bbc {

class InferenceWorker {
 public:
  // What runs on the worker thread for keyframe `id`.
  using PredictFunction = std::function<BasisDepth(int64_t id, const cv::Mat& gray, const cv::Mat& sparse)>;
  // Takes ownership of the predictor; at most `capacity` submissions wait at once.
  InferenceWorker(std::unique_ptr<Predictor> predictor, size_t capacity = 4);
  // Runs `predict` instead of a Predictor (e.g. bases from another source in a test).
  InferenceWorker(PredictFunction predict, size_t capacity = 4);
  // Stops: waiting submissions are dropped (Wait on them throws), the running one finishes.
  ~InferenceWorker();
  InferenceWorker(const InferenceWorker&) = delete;
  InferenceWorker& operator=(const InferenceWorker&) = delete;

  // Queues keyframe `id`; blocks while the queue is full. Throws bbc::Error when the id is
  // already pending or finished-but-not-collected, or after Shutdown().
  void Submit(int64_t id, cv::Mat gray, cv::Mat sparse);
  // Non-blocking Submit: false when the queue is full.
  bool TrySubmit(int64_t id, cv::Mat gray, cv::Mat sparse);
  // Blocks until keyframe `id` is done and hands its result over (once). A prediction that
  // failed rethrows its exception here. Throws bbc::Error for an unknown id.
  BasisDepth Wait(int64_t id);
  // The result when ready (handed over), std::nullopt while pending; rethrows like Wait.
  std::optional<BasisDepth> Poll(int64_t id);
  // Stops accepting work and joins the thread (idempotent).
  void Shutdown();
  // Submitted and not yet collected.
  size_t Outstanding() const;

 private:
  struct Job {
    int64_t id;
    cv::Mat gray, sparse;
  };
  struct Result {
    bool done = false;
    BasisDepth value;
    std::exception_ptr error;
  };
  void Loop();
  bool Enqueue(int64_t id, cv::Mat gray, cv::Mat sparse, bool block);
  std::optional<BasisDepth> Take(int64_t id, bool block);

  std::unique_ptr<Predictor> predictor_;
  PredictFunction predict_;
  const size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Job> queue_;
  std::map<int64_t, Result> results_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace bbc
