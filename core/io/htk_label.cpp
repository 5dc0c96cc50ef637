// STUB — replaced by the HTK implementation.
#include "core/io/htk_label.h"
#include "core/error.h"
namespace facecap::io {
bool SniffHtkLabel(std::span<const std::uint8_t>) { return false; }
core::Annotation ReadHtkLabel(const std::filesystem::path&, const std::string&) { throw Error("not built yet"); }
core::Annotation ParseHtkLabel(std::string_view, const std::string&, const std::string&) { throw Error("not built yet"); }
void WriteHtkLabel(const core::Annotation&, const std::filesystem::path&, const std::string&) { throw Error("not built yet"); }
std::string SerializeHtkLabel(const core::Annotation&, const std::string&) { throw Error("not built yet"); }
}  // namespace facecap::io
