// libFuzzer target: the face rig reader (face::RigFromJson) for a mesh of 9 000 vertices. Anything
// accepted must write and read back to the same rig (identical text); nothing but facecap::Error
// may escape.
#include <cstdint>
#include <string>

#include "core/error.h"
#include "face/face_rig.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  constexpr int kVertices = 9000;
  try {
    const facecap::face::FaceRig rig =
        facecap::face::RigFromJson(std::string(reinterpret_cast<const char*>(data), size), "fuzz_rig.json", kVertices);
    const std::string text = facecap::face::RigToJson(rig);
    const facecap::face::FaceRig again = facecap::face::RigFromJson(text, "again.json", kVertices);
    if (facecap::face::RigToJson(again) != text) __builtin_trap();
    for (const auto& point : rig.feature_points)
      if (point.vertex >= kVertices || point.vertex < -1) __builtin_trap();
  } catch (const facecap::Error&) {
  }
  return 0;
}
