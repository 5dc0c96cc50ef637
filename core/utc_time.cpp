#include "core/utc_time.h"

#include <ctime>

namespace facecap::core {
namespace {

std::string FormatUtc(const char* format) {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, format, &tm);
  return text;
}

}  // namespace

std::string UtcNow() { return FormatUtc("%Y-%m-%dT%H:%M:%SZ"); }

std::string UtcStamp() { return FormatUtc("%Y%m%dT%H%M%SZ"); }

}  // namespace facecap::core
