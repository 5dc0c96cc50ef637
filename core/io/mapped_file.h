#pragma once
// A whole regular file as read-only bytes without copying it: memory-mapped where the system allows,
// else read into memory in one pass. Readers of large binary files (C3D takes of a gigabyte) decode
// straight from the page cache instead of first copying the file into a fresh buffer, which cost
// twice the file's size in memory and most of the reading time.
//
// The file must not be truncated by another process while it is mapped (reading a page past the
// new end raises SIGBUS); facecap replaces files by atomic rename, which leaves a mapped old file
// intact.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>

namespace facecap::io {

class MappedFile {
 public:
  // Opens through OpenRegularFileForReading (FIFOs, devices and folders are refused by name).
  // Throws IoError naming the file.
  explicit MappedFile(const std::filesystem::path& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  std::span<const std::uint8_t> bytes() const { return {data_, size_}; }
  // True when the bytes are a mapping of the file (false: a copy read into memory).
  bool mapped() const { return mapping_ != nullptr; }
  // Asks the system to read [offset, offset + length) ahead, so that decoding does not wait for
  // page faults one by one. A hint: does nothing for a copy or where unsupported.
  void Prefetch(std::size_t offset, std::size_t length) const;
  // Gives back the memory of [offset, offset + length) once it has been decoded: the pages stay in
  // the page cache but stop counting towards this process, so reading a file of N bytes into a
  // take does not hold N more bytes at its peak. Only whole pages inside the range are released;
  // reading the range again afterwards is still valid (the pages fault back in).
  void Release(std::size_t offset, std::size_t length) const;

 private:
  void* mapping_ = nullptr;
  std::string copy_;  // the fallback when the file cannot be mapped
  const std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace facecap::io
