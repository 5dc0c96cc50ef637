#pragma once
// The current time in UTC as facecap writes it: in records ("2026-12-20T19:02:47Z", ISO 8601)
// and in file names ("20261220T190247Z", no separators a file system might mind).
#include <string>

namespace facecap::core {

std::string UtcNow();
std::string UtcStamp();

}  // namespace facecap::core
