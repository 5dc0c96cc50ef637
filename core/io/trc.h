#pragma once
// Motion Analysis TRC (also written by OpenSim, Cortex, Vicon exporters): tab-separated marker
// trajectories with a small key/value header; missing markers are empty fields.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "core/take.h"

namespace facecap::io {

bool SniffTrc(std::span<const std::uint8_t> head);

core::Take ReadTrc(const std::filesystem::path& path);
core::Take ParseTrc(std::string_view text, const std::string& source_name);

void WriteTrc(const core::Take& take, const std::filesystem::path& path);
// `file_name` goes into the PathFileType line.
std::string SerializeTrc(const core::Take& take, const std::string& file_name = "take.trc");

}  // namespace facecap::io
