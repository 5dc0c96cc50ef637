// The shared worker pool: every index runs once, work really runs concurrently, the first
// exception comes back and stops what has not started, and nested or concurrent calls finish;
// the huge-page populate that runs on the pool faults in every page and keeps the contents.
#include "core/parallel.h"

#include <sys/mman.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/memory.h"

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

// Pages of [data, data + bytes) that are resident.
std::size_t ResidentPages(const char* data, std::size_t bytes) {
  const auto page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
  const auto begin = reinterpret_cast<std::uintptr_t>(data) / page * page;
  const auto end = (reinterpret_cast<std::uintptr_t>(data) + bytes + page - 1) / page * page;
  std::vector<unsigned char> resident((end - begin) / page);
  if (::mincore(reinterpret_cast<void*>(begin), end - begin, resident.data()) != 0) return 0;
  std::size_t count = 0;
  for (const unsigned char r : resident) count += r & 1u;
  return count;
}

TEST(AdviseHugePages, PopulatesEveryPageInPartsAndKeepsTheContents) {
  const auto page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
  // An odd size at an odd offset: the parts' cuts and the unaligned ends are both exercised.
  constexpr std::size_t kBytes = (std::size_t{37} << 20) + 4321, kOffset = 123;
  for (const int threads : {1, 2, 3, 8}) {
    // Fresh anonymous memory, untouched: nothing is resident until it is populated.
    void* mapping = ::mmap(nullptr, kBytes + kOffset, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    ASSERT_NE(mapping, MAP_FAILED);
    char* data = static_cast<char*>(mapping) + kOffset;
    ASSERT_EQ(ResidentPages(data, kBytes), 0u);
    core::AdviseHugePages(data, kBytes, threads);
    const std::size_t resident = ResidentPages(data, kBytes);
    if (threads == 1 && resident == 0) {
      ::munmap(mapping, kBytes + kOffset);
      GTEST_SKIP() << "this kernel does not populate (MADV_POPULATE_WRITE needs Linux 5.14)";
    }
    // Every whole page of the range is in (the first page holds the offset, so the range
    // starts one page in; the last partial page is outside the populated range).
    const std::size_t whole = (kBytes - (page - kOffset)) / page;
    EXPECT_GE(resident, whole) << threads << " threads";
    // Populating writes nothing a program can see: a pattern written before survives.
    for (std::size_t i = 0; i < kBytes; i += 4093) data[i] = static_cast<char>(i % 251);
    core::AdviseHugePages(data, kBytes, threads);
    std::size_t wrong = 0;
    for (std::size_t i = 0; i < kBytes; i += 4093) wrong += data[i] != static_cast<char>(i % 251);
    EXPECT_EQ(wrong, 0u) << threads << " threads";
    ::munmap(mapping, kBytes + kOffset);
  }
}

}  // namespace
}  // namespace facecap::test
