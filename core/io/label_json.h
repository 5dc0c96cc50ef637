#pragma once
// The JSON form of a TextGrid written by Montreal Forced Aligner and praatio:
// {"xmin", "xmax", "tiers": [{"class", "name", "xmin", "xmax", "entries": [[start, end, label], …]}]}
// (point tiers: entries [[time, label], …]). MFA's other layout, {"tiers": {"<name>": {"type",
// "entries"}}}, is read too.
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "core/annotation.h"

namespace facecap::io {

bool SniffLabelJson(std::span<const std::uint8_t> head);

core::Annotation ReadLabelJson(const std::filesystem::path& path);
core::Annotation ParseLabelJson(std::string_view text, const std::string& source_name);

void WriteLabelJson(const core::Annotation& annotation, const std::filesystem::path& path);
std::string SerializeLabelJson(const core::Annotation& annotation);

}  // namespace facecap::io
