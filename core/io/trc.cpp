// STUB — replaced by the TRC implementation.
#include "core/io/trc.h"
#include "core/error.h"
namespace facecap::io {
bool SniffTrc(std::span<const std::uint8_t>) { return false; }
core::Take ReadTrc(const std::filesystem::path&) { throw Error("not built yet"); }
core::Take ParseTrc(std::string_view, const std::string&) { throw Error("not built yet"); }
void WriteTrc(const core::Take&, const std::filesystem::path&) { throw Error("not built yet"); }
std::string SerializeTrc(const core::Take&, const std::string&) { throw Error("not built yet"); }
}  // namespace facecap::io
