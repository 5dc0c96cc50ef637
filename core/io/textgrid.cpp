// STUB — replaced by the TextGrid implementation.
#include "core/io/textgrid.h"
#include "core/error.h"
namespace facecap::io {
bool SniffTextGrid(std::span<const std::uint8_t>) { return false; }
core::Annotation ReadTextGrid(const std::filesystem::path&) { throw Error("not built yet"); }
core::Annotation ParseTextGrid(std::string_view, const std::string&) { throw Error("not built yet"); }
void WriteTextGrid(const core::Annotation&, const std::filesystem::path&, TextGridStyle) { throw Error("not built yet"); }
std::string SerializeTextGrid(const core::Annotation&, TextGridStyle) { throw Error("not built yet"); }
}  // namespace facecap::io
