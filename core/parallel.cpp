#include "core/parallel.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace facecap::core {
namespace {

// One ParallelFor call. It lives on the caller's stack: the caller removes it from the queue and
// waits until no helper is inside it before returning.
struct Batch {
  const std::function<void(std::size_t)>* job = nullptr;
  std::size_t count = 0;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex error_mutex;
  std::exception_ptr error;
  int wanted = 0;  // helpers still welcome (pool mutex)
  int active = 0;  // helpers running it (pool mutex)
};

void Run(Batch& batch) {
  for (std::size_t i = batch.next++; i < batch.count; i = batch.next++) {
    if (batch.failed.load(std::memory_order_relaxed)) continue;  // skip what has not started
    try {
      (*batch.job)(i);
    } catch (...) {
      const std::lock_guard lock(batch.error_mutex);
      if (!batch.error) batch.error = std::current_exception();
      batch.failed = true;
    }
  }
}

class Pool {
 public:
  // Never destroyed: workers may still be waiting when static destructors run at exit.
  static Pool& Instance() {
    static Pool* pool = new Pool;
    return *pool;
  }

  void Execute(Batch& batch, int helpers) {
    {
      const std::lock_guard lock(mutex_);
      while (static_cast<int>(workers_.size()) < helpers) workers_.emplace_back([this] { Work(); });
      batch.wanted = helpers;
      queue_.push_back(&batch);
    }
    work_available_.notify_all();
    Run(batch);  // the caller works too, and so finishes even if no helper ever comes
    std::unique_lock lock(mutex_);
    if (const auto it = std::find(queue_.begin(), queue_.end(), &batch); it != queue_.end()) queue_.erase(it);
    helper_left_.wait(lock, [&] { return batch.active == 0; });
  }

 private:
  void Work() {
    std::unique_lock lock(mutex_);
    for (;;) {
      work_available_.wait(lock, [&] { return !queue_.empty(); });
      Batch* batch = queue_.front();
      ++batch->active;
      if (--batch->wanted == 0) queue_.pop_front();
      lock.unlock();
      Run(*batch);
      lock.lock();
      if (--batch->active == 0) helper_left_.notify_all();  // `batch` may be gone after this
    }
  }

  std::mutex mutex_;
  std::condition_variable work_available_, helper_left_;
  std::deque<Batch*> queue_;
  std::vector<std::thread> workers_;
};

}  // namespace

int HardwareThreads() { return std::max(1, static_cast<int>(std::thread::hardware_concurrency())); }

void ParallelFor(std::size_t count, int threads, const std::function<void(std::size_t)>& job) {
  if (threads <= 1 || count <= 1) {
    for (std::size_t i = 0; i < count; ++i) job(i);
    return;
  }
  Batch batch;
  batch.job = &job;
  batch.count = count;
  // More helpers than hardware threads only queue behind each other; 64 bounds a silly request.
  const auto helpers = static_cast<int>(std::min<std::size_t>({count - 1, static_cast<std::size_t>(threads - 1), 64}));
  Pool::Instance().Execute(batch, helpers);
  if (batch.error) std::rethrow_exception(batch.error);
}

}  // namespace facecap::core
