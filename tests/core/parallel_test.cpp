// The shared worker pool: every index runs once, work really runs concurrently, the first
// exception comes back and stops what has not started, and nested or concurrent calls finish.
#include "core/parallel.h"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace facecap::test {
namespace {

TEST(ParallelFor, RunsEveryIndexExactlyOnce) {
  for (const int threads : {1, 2, 4, 16})
    for (const std::size_t count : {std::size_t{0}, std::size_t{1}, std::size_t{7}, std::size_t{1000}}) {
      std::vector<std::atomic<int>> runs(count);
      core::ParallelFor(count, threads, [&](std::size_t i) { ++runs[i]; });
      for (std::size_t i = 0; i < count; ++i)
        ASSERT_EQ(runs[i].load(), 1) << "index " << i << " of " << count << ", " << threads << " threads";
    }
}

TEST(ParallelFor, OneThreadRunsInOrderOnTheCaller) {
  std::vector<std::size_t> order;
  const auto caller = std::this_thread::get_id();
  bool elsewhere = false;
  core::ParallelFor(5, 1, [&](std::size_t i) {
    order.push_back(i);
    elsewhere = elsewhere || std::this_thread::get_id() != caller;
  });
  EXPECT_EQ(order, (std::vector<std::size_t>{0, 1, 2, 3, 4}));
  EXPECT_FALSE(elsewhere);
}

TEST(ParallelFor, TwoThreadsRunTwoJobsAtOnce) {
  // Each job waits for the other to start: only two threads at once can pass (10 s bound, so a
  // serial pool fails instead of hanging).
  std::mutex mutex;
  std::condition_variable cv;
  int started = 0;
  std::atomic<int> met{0};
  core::ParallelFor(2, 2, [&](std::size_t) {
    std::unique_lock lock(mutex);
    ++started;
    cv.notify_all();
    if (cv.wait_for(lock, std::chrono::seconds(10), [&] { return started == 2; })) ++met;
  });
  EXPECT_EQ(met.load(), 2);
}

TEST(ParallelFor, TheFirstExceptionComesBackAndLaterJobsAreSkipped) {
  std::atomic<int> ran{0};
  try {
    core::ParallelFor(100, 1, [&](std::size_t i) {
      ++ran;
      if (i == 3) throw std::runtime_error("job 3 failed");
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "job 3 failed");
  }
  EXPECT_EQ(ran.load(), 4);
  // In parallel: rethrown once every started job ended; most of the rest never start.
  ran = 0;
  EXPECT_THROW(core::ParallelFor(10000, 2, [&](std::size_t i) {
                 ++ran;
                 if (i == 0) throw std::invalid_argument("first");
                 std::this_thread::sleep_for(std::chrono::microseconds(50));
               }),
               std::invalid_argument);
  EXPECT_LT(ran.load(), 100);
}

TEST(ParallelFor, NestedAndConcurrentCallsFinish) {
  std::atomic<long> sum{0};
  core::ParallelFor(8, 2, [&](std::size_t) {
    core::ParallelFor(100, 2, [&](std::size_t j) { sum += static_cast<long>(j); });
  });
  EXPECT_EQ(sum.load(), 8 * 4950);
  std::atomic<long> a{0}, b{0};
  std::thread other([&] { core::ParallelFor(5000, 2, [&](std::size_t j) { a += static_cast<long>(j); }); });
  core::ParallelFor(5000, 2, [&](std::size_t j) { b += static_cast<long>(j); });
  other.join();
  EXPECT_EQ(a.load(), 4999L * 5000 / 2);
  EXPECT_EQ(b.load(), 4999L * 5000 / 2);
}

}  // namespace
}  // namespace facecap::test
