#pragma once
// MPEG-4 ASCII facial animation parameter files (.fap): optional '#' comment lines, a header
// "2.1 <name> <fps> <frames>", then per frame a mask line of 68 0/1 flags and a data line
// "<frame> <value of every sent FAP in FAP order>" where FAP 1 takes 4 tokens and FAP 2 takes 6.
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/fap_sequence.h"

namespace facecap::io {

bool SniffFap(std::span<const std::uint8_t> head);

core::FapSequence ReadFap(const std::filesystem::path& path);
core::FapSequence ParseFap(std::string_view text, const std::string& source_name);

// Values are rounded to integers, as the format's users expect. Throws Error for a value that is
// not finite or beyond ±2^31, IoError when the file cannot be written (`path` then untouched).
void WriteFap(const core::FapSequence& faps, const std::filesystem::path& path);
std::string SerializeFap(const core::FapSequence& faps);

// A stream in which every frame sends the same FAPs, as a synthesis does: written straight from
// its frames × FAPs values (column k holds FAP fap_ids[k], each of 3–68 at most once), the same
// text WriteFap writes for the equivalent FapSequence, without building one.
struct UniformFapStream {
  std::string name;
  double fps = 0;
  std::vector<std::string> comments;
  std::vector<int> fap_ids;
  const Eigen::MatrixXd& values;
};
void WriteFap(const UniformFapStream& stream, const std::filesystem::path& path);

}  // namespace facecap::io
