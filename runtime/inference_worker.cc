#include "runtime/inference_worker.h"

#include "common/check.h"

namespace bbc {

InferenceWorker::InferenceWorker(std::unique_ptr<Predictor> predictor, size_t capacity)
    : predictor_(std::move(predictor)), capacity_(capacity) {
  BBC_CHECK(predictor_ != nullptr) << "InferenceWorker: no predictor";
  BBC_CHECK(capacity_ >= 1) << "InferenceWorker: capacity must be >= 1";
  Predictor* p = predictor_.get();
  predict_ = [p](int64_t, const cv::Mat& gray, const cv::Mat& sparse) { return p->Predict(gray, sparse); };
  thread_ = std::thread([this] { Loop(); });
}

InferenceWorker::InferenceWorker(PredictFunction predict, size_t capacity)
    : predict_(std::move(predict)), capacity_(capacity) {
  BBC_CHECK(predict_ != nullptr) << "InferenceWorker: no predict function";
  BBC_CHECK(capacity_ >= 1) << "InferenceWorker: capacity must be >= 1";
  thread_ = std::thread([this] { Loop(); });
}

InferenceWorker::~InferenceWorker() { Shutdown(); }

void InferenceWorker::Shutdown() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_ && !thread_.joinable()) return;
    stopping_ = true;
    for (Job& job : queue_) {
      Result& r = results_[job.id];
      r.done = true;
      r.error = std::make_exception_ptr(Error("InferenceWorker: shut down before keyframe " + std::to_string(job.id) + " ran"));
    }
    queue_.clear();
  }
  changed_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void InferenceWorker::Loop() {
  for (;;) {
    Job job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      changed_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping
      job = std::move(queue_.front());
      queue_.pop_front();
    }
    changed_.notify_all();  // room in the queue
    Result r;
    try {
      r.value = predict_(job.id, job.gray, job.sparse);
    } catch (...) {
      r.error = std::current_exception();
    }
    r.done = true;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      results_[job.id] = std::move(r);
    }
    changed_.notify_all();
  }
}

bool InferenceWorker::Enqueue(int64_t id, cv::Mat gray, cv::Mat sparse, bool block) {
  std::unique_lock<std::mutex> lock(mutex_);
  BBC_CHECK(!stopping_) << "InferenceWorker: Submit after Shutdown";
  BBC_CHECK(results_.count(id) == 0) << "InferenceWorker: keyframe " << id << " is already submitted";
  if (block) {
    changed_.wait(lock, [&] { return stopping_ || queue_.size() < capacity_; });
    BBC_CHECK(!stopping_) << "InferenceWorker: shut down while keyframe " << id << " waited for room";
  } else if (queue_.size() >= capacity_) {
    return false;
  }
  results_[id] = Result{};
  queue_.push_back(Job{id, std::move(gray), std::move(sparse)});
  lock.unlock();
  changed_.notify_all();
  return true;
}

void InferenceWorker::Submit(int64_t id, cv::Mat gray, cv::Mat sparse) { Enqueue(id, std::move(gray), std::move(sparse), true); }

bool InferenceWorker::TrySubmit(int64_t id, cv::Mat gray, cv::Mat sparse) {
  return Enqueue(id, std::move(gray), std::move(sparse), false);
}

std::optional<BasisDepth> InferenceWorker::Take(int64_t id, bool block) {
  std::unique_lock<std::mutex> lock(mutex_);
  auto it = results_.find(id);
  BBC_CHECK(it != results_.end()) << "InferenceWorker: unknown or already collected keyframe " << id;
  if (block) {
    changed_.wait(lock, [&] { return results_.at(id).done; });
    it = results_.find(id);
  } else if (!it->second.done) {
    return std::nullopt;
  }
  Result r = std::move(it->second);
  results_.erase(it);
  lock.unlock();
  if (r.error) std::rethrow_exception(r.error);
  return std::move(r.value);
}

BasisDepth InferenceWorker::Wait(int64_t id) { return *Take(id, true); }

std::optional<BasisDepth> InferenceWorker::Poll(int64_t id) { return Take(id, false); }

size_t InferenceWorker::Outstanding() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return results_.size();
}

}  // namespace bbc
