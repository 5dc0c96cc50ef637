#pragma once
// Typed errors for I/O, device and user-input boundaries. Programmer errors use FACECAP_CHECK.
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace facecap {

// Base of every error facecap reports to a user. The message says what went wrong and, where it
// can, what to do about it.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// A file whose content does not follow its format. Carries the file and the position (byte offset
// for binary formats, 1-based line for text formats) so the message points at the bad spot.
class FormatError : public Error {
 public:
  struct Position {
    std::optional<std::uint64_t> byte_offset;
    std::optional<std::uint64_t> line;
  };
  FormatError(std::string path, Position position, const std::string& expected);

  static FormatError AtByte(std::string path, std::uint64_t offset, const std::string& expected) {
    return FormatError(std::move(path), Position{offset, std::nullopt}, expected);
  }
  static FormatError AtLine(std::string path, std::uint64_t line, const std::string& expected) {
    return FormatError(std::move(path), Position{std::nullopt, line}, expected);
  }

  const std::string& path() const { return path_; }
  const Position& position() const { return position_; }
  const std::string& detail() const { return detail_; }

 private:
  std::string path_;
  Position position_;
  std::string detail_;
};

// A file or folder that cannot be opened, read or written (permissions, missing, disk full).
class IoError : public Error {
 public:
  using Error::Error;
};

// An Options struct whose field breaks its documented rule; the message names field and rule.
class OptionsError : public Error {
 public:
  using Error::Error;
};

// A long job stopped because its caller asked it to.
class CancelledError : public Error {
 public:
  CancelledError() : Error("cancelled") {}
};

[[noreturn]] void CheckFailed(const char* file, int line, const char* condition);

}  // namespace facecap

// Programmer-error assertion: aborts with the failed condition. Never for bad user input.
#define FACECAP_CHECK(condition) \
  ((condition) ? static_cast<void>(0) : ::facecap::CheckFailed(__FILE__, __LINE__, #condition))
