#pragma once
// Large buffers that are filled right after they are allocated (an hour of synthesised FAPs or
// markers is tens of megabytes). On virtual machines every 4 KiB page fault on first touch is a
// hypervisor exit: measured here, first touch of 100 MB costs 0.28 s with small pages and
// 0.01–0.07 s with transparent huge pages — more than the work done on the data. AdviseHugePages
// asks the kernel for huge pages over the buffer (madvise MADV_HUGEPAGE) before it is touched,
// then faults it in with one call (MADV_POPULATE_WRITE: the unaligned ends that stay in small
// pages no longer fault one by one). Best effort: it changes nothing but speed, does nothing
// below 4 MiB, and is ignored where THP is off or the kernel is older than 5.14.
//
// Faulting a huge page in means the kernel zeroes it (about 6 ms for 65 MB here, a tenth of an
// hour's synthesis kernel when done on one core): with threads > 1 the range is populated in
// 2 MiB-aligned parts on the shared pool.
#include <cstddef>

namespace facecap::core {

void AdviseHugePages(void* data, std::size_t bytes, int threads = 1);

// The same over an Eigen matrix's storage (call between allocation and first touch).
template <typename Matrix>
void AdviseHugePagesFor(Matrix& matrix, int threads = 1) {
  AdviseHugePages(matrix.data(), static_cast<std::size_t>(matrix.size()) * sizeof(typename Matrix::Scalar), threads);
}

}  // namespace facecap::core
