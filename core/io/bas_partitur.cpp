// STUB — replaced by the BAS Partitur implementation.
#include "core/io/bas_partitur.h"
#include "core/error.h"
namespace facecap::io {
bool SniffBasPartitur(std::span<const std::uint8_t>) { return false; }
core::Annotation ReadBasPartitur(const std::filesystem::path&) { throw Error("not built yet"); }
core::Annotation ParseBasPartitur(std::string_view, const std::string&) { throw Error("not built yet"); }
void WriteBasPartitur(const core::Annotation&, const std::filesystem::path&, double) { throw Error("not built yet"); }
std::string SerializeBasPartitur(const core::Annotation&, double) { throw Error("not built yet"); }
}  // namespace facecap::io
