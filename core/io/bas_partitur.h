#pragma once
// BAS Partitur files (WebMAUS output, .par): key lines such as "SAM: 16000", "ORT: 0 word",
// "MAU: begin duration word_index phone" with sample positions. Reading gives a "phones" tier from
// MAU (duration taken as inclusive: a segment spans begin … begin+duration, so the next begins at
// begin+duration+1) and a "words" tier from ORT spanned by the word's MAU segments.
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "core/annotation.h"

namespace facecap::io {

bool SniffBasPartitur(std::span<const std::uint8_t> head);

core::Annotation ReadBasPartitur(const std::filesystem::path& path);
core::Annotation ParseBasPartitur(std::string_view text, const std::string& source_name);

// Writes SAM, ORT (from a "words" tier when present) and MAU (from the "phones" tier or the first
// interval tier) at `sample_rate_hz`.
void WriteBasPartitur(const core::Annotation& annotation, const std::filesystem::path& path,
                      double sample_rate_hz = 16000.0);
std::string SerializeBasPartitur(const core::Annotation& annotation, double sample_rate_hz = 16000.0);

}  // namespace facecap::io
