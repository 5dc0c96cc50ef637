// libFuzzer target: HTK, MFA/praatio JSON and BAS Partitur parsers; the first byte picks one.
#include <cstdint>
#include <string_view>

#include "core/error.h"
#include "core/io/bas_partitur.h"
#include "core/io/htk_label.h"
#include "core/io/label_json.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    switch (data[0] % 3) {
      case 0: facecap::io::ParseHtkLabel(text, "fuzz.lab"); break;
      case 1: facecap::io::ParseLabelJson(text, "fuzz.json"); break;
      default: facecap::io::ParseBasPartitur(text, "fuzz.par"); break;
    }
  } catch (const facecap::Error&) {
  }
  return 0;
}
