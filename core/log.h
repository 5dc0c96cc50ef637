#pragma once
// One logger for the whole suite (spdlog underneath). Libraries log; they never print.
#include <spdlog/spdlog.h>

namespace facecap {

// The shared "facecap" logger, created on first use, writing to stderr.
spdlog::logger& Log();

// Sets the level from a name ("trace", "debug", "info", "warn", "error", "off"); returns false for
// an unknown name.
bool SetLogLevel(std::string_view level);

}  // namespace facecap
