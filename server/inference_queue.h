// The model behind one queue, as in the llama.cpp server: HTTP threads parse and format, and every
// model call runs on the queue's single worker thread, in arrival order. The model therefore needs
// no locks, and its OpenMP threads are never shared. The queue is bounded: when it is full a new
// job is refused at once (the route answers 503 with Retry-After) instead of waiting without end.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace slv::server {

class QueueFull : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class InferenceQueue {
 public:
  // `capacity`: jobs that may wait, not counting the one running.
  explicit InferenceQueue(size_t capacity);
  ~InferenceQueue();  // runs what is queued, then joins the worker
  InferenceQueue(const InferenceQueue&) = delete;
  InferenceQueue& operator=(const InferenceQueue&) = delete;

  // Runs `job` on the worker and returns its result, or rethrows what it threw. Throws QueueFull
  // when `capacity` jobs are waiting.
  template <typename Job>
  auto run(Job job) -> decltype(job()) {
    using Result = decltype(job());
    auto task = std::make_shared<std::packaged_task<Result()>>(std::move(job));
    std::future<Result> result = task->get_future();
    push([task] { (*task)(); });
    return result.get();
  }

  size_t waiting() const;  // jobs queued, not counting the one running

 private:
  void push(std::function<void()> job);
  void work();

  const size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<std::function<void()>> jobs_;
  bool stopping_ = false;
  std::thread worker_;
};

}  // namespace slv::server
