#include "core/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>

namespace facecap {

spdlog::logger& Log() {
  static std::shared_ptr<spdlog::logger> logger = [] {
    auto created = spdlog::stderr_color_mt("facecap");
    created->set_pattern("[%l] %v");
    created->set_level(spdlog::level::warn);
    return created;
  }();
  return *logger;
}

bool SetLogLevel(std::string_view level) {
  auto parsed = spdlog::level::from_str(std::string(level));
  if (parsed == spdlog::level::off && level != "off") return false;
  Log().set_level(parsed);
  return true;
}

}  // namespace facecap
