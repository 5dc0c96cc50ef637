#pragma once
// HTK label files: "start end label [score]" per line, times in 100 ns units; one tier per file
// (a "///" line separates alternative transcriptions, of which the first is kept).
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "core/annotation.h"

namespace facecap::io {

bool SniffHtkLabel(std::span<const std::uint8_t> head);

// The tier is named `tier_name` ("phones" by default).
core::Annotation ReadHtkLabel(const std::filesystem::path& path, const std::string& tier_name = "phones");
core::Annotation ParseHtkLabel(std::string_view text, const std::string& source_name,
                               const std::string& tier_name = "phones");

// Writes the interval tier named `tier_name`, or when empty the tier named "phones", else the first
// interval tier. Empty intervals are left out. Throws Error when there is no interval tier.
void WriteHtkLabel(const core::Annotation& annotation, const std::filesystem::path& path,
                   const std::string& tier_name = "");
std::string SerializeHtkLabel(const core::Annotation& annotation, const std::string& tier_name = "");

}  // namespace facecap::io
