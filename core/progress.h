#pragma once
// Progress reporting and cancellation for long jobs, shared by the CLI (progress bar) and the
// studio (progress panel). A job calls Report() now and then and ThrowIfCancelled() between units
// of work; it never prints.
#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "core/error.h"

namespace facecap {

struct ProgressEvent {
  std::string_view stage;  // e.g. "read", "head frame", "take 3/70"
  double fraction = 0.0;   // 0..1 within the whole job; negative = unknown
};

using ProgressCallback = std::function<void(const ProgressEvent&)>;

// Shared flag a UI sets to stop a job; cheap to copy.
class CancelToken {
 public:
  CancelToken() : flag_(std::make_shared<std::atomic<bool>>(false)) {}
  void Cancel() { flag_->store(true, std::memory_order_relaxed); }
  bool cancelled() const { return flag_->load(std::memory_order_relaxed); }

 private:
  std::shared_ptr<std::atomic<bool>> flag_;
};

// What a long job receives: both parts optional.
struct JobControl {
  ProgressCallback progress;
  CancelToken cancel;

  void Report(std::string_view stage, double fraction) const {
    if (progress) progress(ProgressEvent{stage, fraction});
  }
  void ThrowIfCancelled() const {
    if (cancel.cancelled()) throw CancelledError();
  }
};

}  // namespace facecap
