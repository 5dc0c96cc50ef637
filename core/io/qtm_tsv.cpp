// STUB — replaced by the TSV implementation.
#include "core/io/qtm_tsv.h"
#include "core/error.h"
namespace facecap::io {
bool SniffQtmTsv(std::span<const std::uint8_t>) { return false; }
core::Take ReadQtmTsv(const std::filesystem::path&) { throw Error("not built yet"); }
core::Take ParseQtmTsv(std::string_view, const std::string&) { throw Error("not built yet"); }
std::vector<core::AnalogChannel> ReadQtmAnalogTsv(const std::filesystem::path&) { throw Error("not built yet"); }
std::vector<core::AnalogChannel> ParseQtmAnalogTsv(std::string_view, const std::string&) { throw Error("not built yet"); }
void WriteQtmTsv(const core::Take&, const std::filesystem::path&) { throw Error("not built yet"); }
std::string SerializeQtmTsv(const core::Take&) { throw Error("not built yet"); }
std::string SerializeQtmAnalogTsv(const core::Take&) { throw Error("not built yet"); }
}  // namespace facecap::io
