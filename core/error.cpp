#include "core/error.h"

#include <cstdio>
#include <cstdlib>

#include <fmt/format.h>

namespace facecap {
namespace {

std::string Describe(const std::string& path, const FormatError::Position& position,
                     const std::string& expected) {
  // fmt rather than operator+ chains: GCC 12 emits a false -Wrestrict on those.
  std::string where = fmt::format("{}", path.empty() ? "<memory>" : path);
  if (position.line) where += fmt::format(":{}", *position.line);
  if (position.byte_offset) where += fmt::format(" at byte {}", *position.byte_offset);
  return fmt::format("{}: {}", where, expected);
}

}  // namespace

FormatError::FormatError(std::string path, Position position, const std::string& expected)
    : Error(Describe(path, position, expected)),
      path_(std::move(path)),
      position_(position),
      detail_(expected) {}

void CheckFailed(const char* file, int line, const char* condition) {
  std::fprintf(stderr, "facecap internal error: %s:%d: check failed: %s\n", file, line, condition);
  std::abort();
}

}  // namespace facecap
