// libFuzzer target: session.json through core::SessionInfo. Anything accepted must write and read
// again to the same record, and nothing but facecap::Error may escape.
#include <cstdint>
#include <string>

#include "core/error.h"
#include "core/session.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const facecap::core::SessionInfo info = facecap::core::SessionInfo::FromJsonText(
        std::string(reinterpret_cast<const char*>(data), size), "fuzz.json");
    const std::string text = info.ToJsonText();
    const facecap::core::SessionInfo again = facecap::core::SessionInfo::FromJsonText(text, "again.json");
    if (again.ToJsonText() != text) __builtin_trap();
  } catch (const facecap::Error&) {
  }
  return 0;
}
