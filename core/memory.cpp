#include "core/memory.h"

#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>

namespace facecap::core {
namespace {

#ifdef MADV_POPULATE_WRITE
constexpr int kPopulateWrite = MADV_POPULATE_WRITE;
#else
constexpr int kPopulateWrite = 23;  // the Linux value, for headers older than the kernel
#endif

}  // namespace

void AdviseHugePages(void* data, std::size_t bytes) {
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
  ::madvise(reinterpret_cast<void*>(begin), end - begin, kPopulateWrite);
}

}  // namespace facecap::core
