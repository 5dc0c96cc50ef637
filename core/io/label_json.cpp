// STUB — replaced by the JSON label implementation.
#include "core/io/label_json.h"
#include "core/error.h"
namespace facecap::io {
bool SniffLabelJson(std::span<const std::uint8_t>) { return false; }
core::Annotation ReadLabelJson(const std::filesystem::path&) { throw Error("not built yet"); }
core::Annotation ParseLabelJson(std::string_view, const std::string&) { throw Error("not built yet"); }
void WriteLabelJson(const core::Annotation&, const std::filesystem::path&) { throw Error("not built yet"); }
std::string SerializeLabelJson(const core::Annotation&) { throw Error("not built yet"); }
}  // namespace facecap::io
