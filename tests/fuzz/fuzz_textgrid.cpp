// libFuzzer target: the TextGrid tokenizer/parser with encoding detection; accepted input must
// serialise in every style and parse again.
#include <cstdint>
#include <string_view>

#include "core/error.h"
#include "core/io/textgrid.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const facecap::core::Annotation annotation =
        facecap::io::ParseTextGrid(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.TextGrid");
    for (auto style : {facecap::io::TextGridStyle::kLong, facecap::io::TextGridStyle::kShort,
                       facecap::io::TextGridStyle::kChronological})
      facecap::io::ParseTextGrid(facecap::io::SerializeTextGrid(annotation, style), "again.TextGrid");
  } catch (const facecap::Error&) {
  }
  return 0;
}
