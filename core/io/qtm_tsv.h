#pragma once
// Qualisys QTM TSV exports: the 3D file (`name.tsv`) and the analog file (`name_a.tsv`).
// Every header key of FACTS.md is optional (older exports lack many); the Frame/Time columns may be
// present or not; zero triplets mean a missing marker.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/take.h"

namespace facecap::io {

bool SniffQtmTsv(std::span<const std::uint8_t> head);

// Reads the 3D export; if a sibling `<stem>_a.tsv` exists its channels are attached as analog.
core::Take ReadQtmTsv(const std::filesystem::path& path);
core::Take ParseQtmTsv(std::string_view text, const std::string& source_name);

// The analog export on its own.
std::vector<core::AnalogChannel> ReadQtmAnalogTsv(const std::filesystem::path& path);
std::vector<core::AnalogChannel> ParseQtmAnalogTsv(std::string_view text, const std::string& source_name);

// Writes the 3D export (FILE_VERSION 2 header with Frame/Time columns) and, when the take has analog
// channels, `<stem>_a.tsv` beside it. Missing markers are written as 0 0 0, as QTM does.
void WriteQtmTsv(const core::Take& take, const std::filesystem::path& path);
std::string SerializeQtmTsv(const core::Take& take);
std::string SerializeQtmAnalogTsv(const core::Take& take);

}  // namespace facecap::io
