// libFuzzer target: take.json through core::TakeInfo. Anything accepted must save and load again
// to the same record (byte-identical text), and nothing but facecap::Error may escape.
#include <cstdint>
#include <string>

#include "core/error.h"
#include "core/take_info.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const facecap::core::TakeInfo info =
        facecap::core::TakeInfo::FromJsonText(std::string(reinterpret_cast<const char*>(data), size), "fuzz.json");
    const std::string text = info.ToJsonText();
    const facecap::core::TakeInfo again = facecap::core::TakeInfo::FromJsonText(text, "again.json");
    if (again.ToJsonText() != text) __builtin_trap();
  } catch (const facecap::Error&) {
  }
  return 0;
}
