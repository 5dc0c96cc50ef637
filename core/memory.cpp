#include "core/memory.h"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>

#include "core/parallel.h"

namespace facecap::core {
namespace {

#ifdef MADV_POPULATE_WRITE
constexpr int kPopulateWrite = MADV_POPULATE_WRITE;
#else
constexpr int kPopulateWrite = 23;  // the Linux value, for headers older than the kernel
#endif

}  // namespace

void AdviseHugePages(void* data, std::size_t bytes, int threads) {
  constexpr std::size_t kWorthIt = std::size_t{4} << 20;
  if (data == nullptr || bytes < kWorthIt) return;
  // madvise wants a page-aligned start; the partial pages at either end keep small pages.
  const auto page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
  const auto begin = (reinterpret_cast<std::uintptr_t>(data) + page - 1) / page * page;
  const auto end = (reinterpret_cast<std::uintptr_t>(data) + bytes) / page * page;
  if (end <= begin) return;
  ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
  // Then fault the whole range in with one call (Linux 5.14+; elsewhere it fails and the first
  // touch faults as before): malloc's large blocks are not 2 MiB aligned, so up to 2 MiB at each
  // end stays in small pages, ~500 faults of ~11 µs per buffer; populated here they cost a third
  // (measured on this VM: 65 MB advised 0.0135 s CPU, advised and populated 0.008 s).
  // Parts of whole huge pages (at least 8 MiB each), so that no huge page is zeroed twice over.
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20, kLeastPart = std::uintptr_t{8} << 20;
  const std::uintptr_t parts = std::clamp<std::uintptr_t>((end - begin) / kLeastPart, 1, static_cast<std::uintptr_t>(std::max(threads, 1)));
  if (parts == 1) {
    ::madvise(reinterpret_cast<void*>(begin), end - begin, kPopulateWrite);
    return;
  }
  const auto cut = [&](std::uintptr_t p) {
    if (p == 0) return begin;
    if (p == parts) return end;
    return (begin + (end - begin) * p / parts) / kHuge * kHuge;
  };
  ParallelFor(parts, threads, [&](std::size_t p) {
    const std::uintptr_t from = cut(p), to = cut(p + 1);
    if (to > from) ::madvise(reinterpret_cast<void*>(from), to - from, kPopulateWrite);
  });
}

}  // namespace facecap::core
