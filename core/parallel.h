#pragma once
// Data-parallel loops on a process-wide pool of worker threads that start once and then wait for
// work: a call costs a wake-up, not a thread start (synthesis makes several such calls per
// utterance and spent a tenth of its time starting threads and unmapping their stacks). Workers
// start when a call first needs them and take that thread's scheduling priority (in the studio,
// a background job's lowered one).
#include <cstddef>
#include <functional>

namespace facecap::core {

// Runs job(i) for every i in [0, count) on up to `threads` threads, the caller's included (so
// threads <= 1 runs everything inline, in order). Indices are handed out in increasing order as
// threads become free. If a job throws, jobs not yet started are skipped and the first exception
// is rethrown here once every started job has ended. Jobs may call ParallelFor themselves.
void ParallelFor(std::size_t count, int threads, const std::function<void(std::size_t)>& job);

// std::thread::hardware_concurrency(), at least 1.
int HardwareThreads();

}  // namespace facecap::core
