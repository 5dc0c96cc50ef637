#include "core/io/mapped_file.h"

#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "core/error.h"
#include "core/io/file_util.h"

namespace facecap::io {
namespace {

constexpr std::uintptr_t kPage = 4096;

// The whole pages inside [begin, begin + length).
bool InnerPages(const std::uint8_t* data, std::size_t offset, std::size_t length, std::uintptr_t& first,
                std::uintptr_t& end) {
  const auto begin = reinterpret_cast<std::uintptr_t>(data) + offset;
  first = (begin + kPage - 1) & ~(kPage - 1);
  end = (begin + length) & ~(kPage - 1);
  return end > first;
}

}  // namespace

MappedFile::MappedFile(const std::filesystem::path& path) {
  const int fd = OpenRegularFileForReading(path);
  struct stat status {};
  if (::fstat(fd, &status) != 0) {
    const int error = errno;
    ::close(fd);
    throw IoError("cannot read " + path.string() + ": " + std::strerror(error));
  }
  size_ = static_cast<std::size_t>(status.st_size);
  if (size_ > 0) {
    void* mapping = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (mapping != MAP_FAILED) {
      mapping_ = mapping;
      data_ = static_cast<const std::uint8_t*>(mapping);
      ::madvise(mapping_, size_, MADV_SEQUENTIAL);
    }
  }
  ::close(fd);
  if (mapping_ == nullptr) {
    // Not mappable (an empty file, a file system without mmap): read it whole, as before.
    copy_ = ReadFileBytes(path);
    data_ = reinterpret_cast<const std::uint8_t*>(copy_.data());
    size_ = copy_.size();
  }
}

MappedFile::~MappedFile() {
  if (mapping_ != nullptr) ::munmap(mapping_, size_);
}

void MappedFile::Prefetch(std::size_t offset, std::size_t length) const {
  if (mapping_ == nullptr || offset >= size_) return;
  length = std::min(length, size_ - offset);
  const auto begin = (reinterpret_cast<std::uintptr_t>(data_) + offset) & ~(kPage - 1);
  const auto end = reinterpret_cast<std::uintptr_t>(data_) + offset + length;
#ifdef MADV_POPULATE_READ
  // Maps every page of the range in one call (Linux 5.14); page faults one by one cost about as
  // much as the decoding in a VM.
  if (::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_POPULATE_READ) == 0) return;
#endif
  ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_WILLNEED);
}

void MappedFile::Release(std::size_t offset, std::size_t length) const {
  if (mapping_ == nullptr || offset >= size_) return;
  std::uintptr_t first = 0, end = 0;
  if (InnerPages(data_, offset, std::min(length, size_ - offset), first, end))
    ::madvise(reinterpret_cast<void*>(first), end - first, MADV_DONTNEED);
}

}  // namespace facecap::io
