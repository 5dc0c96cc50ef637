// STUB — replaced by the C3D implementation.
#include "core/io/c3d.h"
#include "core/error.h"
namespace facecap::io {
void C3dWriteOptions::Check() const {}
bool SniffC3d(std::span<const std::uint8_t>) { return false; }
core::Take ReadC3d(const std::filesystem::path&) { throw Error("C3D reading not built yet"); }
core::Take ParseC3d(std::span<const std::uint8_t>, const std::string&) { throw Error("C3D reading not built yet"); }
void WriteC3d(const core::Take&, const std::filesystem::path&, const C3dWriteOptions&) { throw Error("C3D writing not built yet"); }
std::string SerializeC3d(const core::Take&, const C3dWriteOptions&) { throw Error("C3D writing not built yet"); }
}  // namespace facecap::io
