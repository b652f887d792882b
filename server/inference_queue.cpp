#include "server/inference_queue.h"

namespace slv::server {

InferenceQueue::InferenceQueue(size_t capacity)
    : capacity_(capacity), worker_([this] { work(); }) {}

InferenceQueue::~InferenceQueue() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  ready_.notify_all();
  worker_.join();
}

size_t InferenceQueue::waiting() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return jobs_.size();
}

void InferenceQueue::push(std::function<void()> job) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (jobs_.size() >= capacity_)
      throw QueueFull("the inference queue is full (" + std::to_string(capacity_) + " waiting)");
    jobs_.push_back(std::move(job));
  }
  ready_.notify_one();
}

void InferenceQueue::work() {
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      ready_.wait(lock, [this] { return stopping_ || !jobs_.empty(); });
      if (jobs_.empty()) return;  // stopping, and nothing left to run
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    job();  // a packaged_task: exceptions go to the waiting caller
  }
}

}  // namespace slv::server
