// libFuzzer target: a marker layout (layout.json) through core::MarkerLayout::FromJsonText.
// Anything accepted must write and read back to the same layout (identical text); nothing but
// facecap::Error may escape.
#include <cstdint>
#include <string>

#include "core/error.h"
#include "core/marker_layout.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const facecap::core::MarkerLayout layout = facecap::core::MarkerLayout::FromJsonText(
        std::string(reinterpret_cast<const char*>(data), size), "fuzz_layout.json");
    const std::string text = layout.ToJsonText();
    const facecap::core::MarkerLayout again = facecap::core::MarkerLayout::FromJsonText(text, "again.json");
    if (again.ToJsonText() != text || again.size() != layout.size()) __builtin_trap();
    for (int i = 0; i < layout.size(); ++i)
      if (layout.Find(layout.markers[i].name) != i) __builtin_trap();  // names are unique
  } catch (const facecap::Error&) {
  }
  return 0;
}
