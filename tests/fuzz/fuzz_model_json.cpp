// libFuzzer target: the model-file loader; an accepted model must serialise, load again and
// synthesise finite FAPs for a short viseme sequence.
#include <cstdint>
#include <string>

#include "core/error.h"
#include "training/model.h"
#include "training/synthesis.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const facecap::train::Model model =
        facecap::train::ModelFromJson(std::string(reinterpret_cast<const char*>(data), size), "fuzz.json");
    const facecap::train::Model again = facecap::train::ModelFromJson(facecap::train::ModelToJson(model), "again.json");
    const int classes = again.class_count();
    std::vector<facecap::core::Segment> segments{{0.0, 0.1, 0}, {0.1, 0.2, classes - 1}, {0.2, 0.3, 0}};
    const auto result = facecap::train::Synthesize(again, segments, 5);
    if (!result.faps.allFinite()) __builtin_trap();
  } catch (const facecap::Error&) {
  }
  return 0;
}
