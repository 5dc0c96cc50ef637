#include "core/io/fap_file.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/parallel.h"

namespace facecap::io {
namespace {

// Tokens each FAP takes on a data line: FAP 1 (viseme) 4, FAP 2 (expression) 6, others 1.
int TokenCount(int fap) { return fap == 1 ? 4 : fap == 2 ? 6 : 1; }

constexpr double kMaxFapMagnitude = 2147483647.0;

bool NextContentLine(LineReader& reader, std::string_view& line) {
  while (reader.Next(line)) {
    line = Trim(line);
    if (!line.empty() && line.front() != '#') return true;
  }
  return false;
}

}  // namespace

bool SniffFap(std::span<const std::uint8_t> head) {
  LineReader reader(std::string_view(reinterpret_cast<const char*>(head.data()), head.size()));
  std::string_view line;
  if (!NextContentLine(reader, line)) return false;
  std::vector<std::string_view> fields;
  SplitWhitespaceInto(line, fields);
  double fps = 0;
  std::int64_t frames = 0;
  return fields.size() == 4 && fields[0] == "2.1" && ParseDouble(fields[2], fps) && ParseInt64(fields[3], frames);
}

core::FapSequence ParseFap(std::string_view text, const std::string& source_name) {
  text = StripUtf8Bom(text);
  LineReader reader(text);
  std::string_view line;
  std::vector<std::string> comments;
  // Header, collecting the leading comments.
  bool found_header = false;
  while (reader.Next(line)) {
    const std::string_view trimmed = Trim(line);
    if (trimmed.empty()) continue;
    if (trimmed.front() == '#') {
      comments.emplace_back(Trim(trimmed.substr(1)));
      continue;
    }
    found_header = true;
    line = trimmed;
    break;
  }
  if (!found_header) throw FormatError::AtLine(source_name, reader.line_number() + 1, "the header \"2.1 <name> <fps> <frames>\"");
  std::vector<std::string_view> fields;
  SplitWhitespaceInto(line, fields);
  double fps = 0;
  std::int64_t declared_frames = 0;
  if (fields.size() != 4 || fields[0] != "2.1" || !ParseDouble(fields[2], fps) ||
      !ParseInt64(fields[3], declared_frames))
    throw FormatError::AtLine(source_name, reader.line_number(), "the header \"2.1 <name> <fps> <frames>\", found \"" +
                                                                     std::string(line.substr(0, 80)) + "\"");
  if (!(fps > 0 && fps <= 10000) || declared_frames < 0)
    throw FormatError::AtLine(source_name, reader.line_number(), "a frame rate in (0, 10000] and a frame count >= 0");
  // Every frame takes at least two short lines, so the text bounds how many can really follow;
  // never size storage from the header alone.
  const std::int64_t max_frames = static_cast<std::int64_t>(text.size() / 4) + 1;
  if (declared_frames > max_frames)
    throw FormatError::AtLine(source_name, reader.line_number(),
                              "a frame count the file can hold; header says " + std::to_string(declared_frames) +
                                  " frames in " + std::to_string(text.size()) + " bytes");

  core::FapSequence faps(declared_frames, fps);
  faps.name = std::string(fields[1]);
  faps.comments = std::move(comments);
  for (std::int64_t frame = 0; frame < declared_frames; ++frame) {
    if (!NextContentLine(reader, line))
      throw FormatError::AtLine(source_name, reader.line_number() + 1,
                                "the mask line of frame " + std::to_string(frame) + " (header declares " +
                                    std::to_string(declared_frames) + " frames)");
    SplitWhitespaceInto(line, fields);
    // A mask written without spaces ("0011…") is accepted too.
    std::array<char, core::kFapCount> mask{};
    bool mask_shaped = false;
    if (fields.size() == 1 && fields[0].size() == core::kFapCount) {
      std::copy(fields[0].begin(), fields[0].end(), mask.begin());
      mask_shaped = true;
    } else if (fields.size() == core::kFapCount) {
      for (std::size_t i = 0; i < mask.size(); ++i) mask[i] = fields[i].size() == 1 ? fields[i][0] : '?';
      mask_shaped = true;
    }
    if (!mask_shaped)
      throw FormatError::AtLine(source_name, reader.line_number(),
                                "a mask of 68 flags (0/1) for frame " + std::to_string(frame) + ", found " +
                                    std::to_string(fields.size()) + " fields");
    int tokens_needed = 1;
    for (int fap = 1; fap <= core::kFapCount; ++fap) {
      const char flag = mask[static_cast<size_t>(fap - 1)];
      if (flag != '0' && flag != '1')
        throw FormatError::AtLine(source_name, reader.line_number(),
                                  "mask flag " + std::to_string(fap) + " of frame " + std::to_string(frame) + " to be 0 or 1");
      faps.mask(frame, fap - 1) = flag == '1';
      if (flag == '1') tokens_needed += TokenCount(fap);
    }
    if (!NextContentLine(reader, line))
      throw FormatError::AtLine(source_name, reader.line_number() + 1, "the data line of frame " + std::to_string(frame));
    SplitWhitespaceInto(line, fields);
    if (static_cast<int>(fields.size()) != tokens_needed)
      throw FormatError::AtLine(source_name, reader.line_number(),
                                std::to_string(tokens_needed) + " tokens (frame number + the masked FAPs) for frame " +
                                    std::to_string(frame) + ", found " + std::to_string(fields.size()));
    std::int64_t frame_number = 0;
    if (!ParseInt64(fields[0], frame_number))
      throw FormatError::AtLine(source_name, reader.line_number(), "a frame number, found \"" + std::string(fields[0]) + "\"");
    std::size_t token = 1;
    for (int fap = 1; fap <= core::kFapCount; ++fap) {
      if (!faps.mask(frame, fap - 1)) continue;
      const int count = TokenCount(fap);
      std::array<double, 6> numbers{};
      for (int k = 0; k < count; ++k) {
        // FAP values are integers in the standard; the bound keeps the int conversions of FAPs 1
        // and 2 (and the rounding when writing) defined for any input.
        double& number = numbers[static_cast<size_t>(k)];
        if (!ParseDouble(fields[token], number) || !std::isfinite(number) || std::abs(number) > kMaxFapMagnitude)
          throw FormatError::AtLine(source_name, reader.line_number(),
                                    "a number within +-2^31 for FAP " + std::to_string(fap) + ", found \"" +
                                        std::string(fields[token]) + "\"");
        ++token;
      }
      if (fap == 1) for (int k = 0; k < 4; ++k) faps.viseme[static_cast<size_t>(frame)][static_cast<size_t>(k)] = static_cast<int>(numbers[static_cast<size_t>(k)]);
      else if (fap == 2) for (int k = 0; k < 6; ++k) faps.expression[static_cast<size_t>(frame)][static_cast<size_t>(k)] = static_cast<int>(numbers[static_cast<size_t>(k)]);
      else faps.values(frame, fap - 1) = numbers[0];
    }
  }
  if (NextContentLine(reader, line))
    throw FormatError::AtLine(source_name, reader.line_number(),
                              "the end of the file after the " + std::to_string(declared_frames) +
                                  " frames the header declares");
  return faps;
}

core::FapSequence ReadFap(const std::filesystem::path& path) { return ParseFap(ReadFileBytes(path), path.string()); }

namespace {

// Writers format into one string (to_chars, no streams: an hour of synthesis is ~55 MB of text)
// and hand it to the file a chunk at a time.
constexpr std::size_t kChunkBytes = std::size_t{1} << 20;

std::string HeaderText(const std::vector<std::string>& comments, std::string name, double fps, std::int64_t frames) {
  std::string out;
  for (const auto& comment : comments) out += "# " + comment + "\n";
  if (name.empty()) name = "facecap";
  for (char& c : name)
    if (c == ' ' || c == '\t') c = '_';
  return out + "2.1 " + name + " " + FormatDouble(fps) + " " + std::to_string(frames) + "\n";
}

// std::llround (halves away from zero) for |value| <= 2^31, inline: the library call was a fifth
// of formatting a synthesis. Exact: value − trunc(value) has no rounding error at these sizes.
long long RoundToInteger(double value) {
  const auto whole = static_cast<long long>(value);
  const double fraction = value - static_cast<double>(whole);
  return whole + (fraction >= 0.5) - (fraction <= -0.5);
}

void AppendInteger(std::string& out, long long value) {
  char number[24];
  out.append(number, std::to_chars(number, number + sizeof(number), value).ptr);
}

void AppendValue(std::string& out, double value, int fap, std::int64_t frame) {
  if (!std::isfinite(value) || std::abs(value) > kMaxFapMagnitude)
    throw Error("cannot write FAP " + std::to_string(fap) + " of frame " + std::to_string(frame) + " = " +
                FormatDouble(value) + " to a .fap file: values must be finite and within +-2^31");
  out += ' ';
  AppendInteger(out, RoundToInteger(value));
}

// "f f f … f\n": the 68 flags of a mask line, separated by spaces.
std::string MaskLine(const std::array<bool, core::kFapCount>& sent) {
  std::string line(2 * core::kFapCount, ' ');
  for (std::size_t i = 0; i < sent.size(); ++i) line[2 * i] = sent[i] ? '1' : '0';
  line.back() = '\n';
  return line;
}

void AppendFrame(std::string& out, const core::FapSequence& faps, std::int64_t frame) {
  std::array<bool, core::kFapCount> sent{};
  for (int fap = 1; fap <= core::kFapCount; ++fap) sent[static_cast<std::size_t>(fap - 1)] = faps.mask(frame, fap - 1);
  out += MaskLine(sent);
  AppendInteger(out, frame);
  for (int fap = 1; fap <= core::kFapCount; ++fap) {
    if (!sent[static_cast<std::size_t>(fap - 1)]) continue;
    if (fap == 1) {
      for (int v : faps.viseme[static_cast<size_t>(frame)]) (out += ' ', AppendInteger(out, v));
    } else if (fap == 2) {
      for (int v : faps.expression[static_cast<size_t>(frame)]) (out += ' ', AppendInteger(out, v));
    } else {
      AppendValue(out, faps.values(frame, fap - 1), fap, frame);
    }
  }
  out += '\n';
}

}  // namespace

std::string SerializeFap(const core::FapSequence& faps) {
  std::string out = HeaderText(faps.comments, faps.name, faps.fps, faps.frame_count());
  for (std::int64_t frame = 0; frame < faps.frame_count(); ++frame) AppendFrame(out, faps, frame);
  return out;
}

void WriteFap(const core::FapSequence& faps, const std::filesystem::path& path) {
  AtomicFileWriter file(path);
  std::string out = HeaderText(faps.comments, faps.name, faps.fps, faps.frame_count());
  out.reserve(kChunkBytes + 4096);
  for (std::int64_t frame = 0; frame < faps.frame_count(); ++frame) {
    AppendFrame(out, faps, frame);
    if (out.size() >= kChunkBytes) {
      file.Write(out);
      out.clear();
    }
  }
  file.Write(out);
  file.Commit();
}

void WriteFap(const UniformFapStream& stream, const std::filesystem::path& path) {
  const Eigen::MatrixXd& values = stream.values;
  std::array<bool, core::kFapCount> sent{};
  for (const int fap : stream.fap_ids) {
    if (fap < 3 || fap > core::kFapCount || sent[static_cast<std::size_t>(fap - 1)])
      throw Error("a uniform FAP stream sends each of FAPs 3–68 at most once; FAP " + std::to_string(fap) + " is not");
    sent[static_cast<std::size_t>(fap - 1)] = true;
  }
  if (values.cols() != static_cast<Eigen::Index>(stream.fap_ids.size()))
    throw Error("a uniform FAP stream needs one column per FAP: " + std::to_string(values.cols()) + " columns for " +
                std::to_string(stream.fap_ids.size()) + " FAPs");
  // Columns in FAP order, as the data line lists them.
  std::vector<Eigen::Index> column_of_fap;
  for (int fap = 3; fap <= core::kFapCount; ++fap)
    if (sent[static_cast<std::size_t>(fap - 1)])
      column_of_fap.push_back(std::find(stream.fap_ids.begin(), stream.fap_ids.end(), fap) - stream.fap_ids.begin());
  const std::string mask_line = MaskLine(sent);
  // One frame's line at most: frame number, then " -2147483648" per value.
  const std::size_t max_frame_bytes = mask_line.size() + 21 + 12 * column_of_fap.size() + 1;
  // Blocks of frames are formatted on the cores side by side, then written in order; a bad value
  // is reported for the first frame that has one, whichever thread met it.
  constexpr Eigen::Index kFramesPerBlock = 4096;
  const int threads = values.rows() < 4 * kFramesPerBlock ? 1 : core::HardwareThreads();
  // Each block's text goes into a buffer of the block's worst-case size, allocated once and not
  // zero-filled (std::string::resize would clear ~130 MB per hour of frames for nothing).
  struct Text {
    std::unique_ptr<char[]> bytes;
    std::size_t size = 0;
    std::string error;
  };
  std::vector<Text> blocks(static_cast<std::size_t>(threads));
  for (Text& block : blocks) block.bytes.reset(new char[max_frame_bytes * kFramesPerBlock]);
  // The values are frames × FAPs column-major and a line wants one frame's FAPs: a few hundred
  // frames at a time are copied into line order first (columns read in sequence, 78 KB that stay
  // in cache), where reading a frame's 38 values straight was 38 strided streams.
  constexpr Eigen::Index kFramesInLineOrder = 256;
  const auto fap_count = static_cast<Eigen::Index>(column_of_fap.size());
  auto format = [&](Eigen::Index first, Eigen::Index last, Text& out) {
    char* const begin = out.bytes.get();
    char* p = begin;
    std::vector<double> lines(static_cast<std::size_t>(kFramesInLineOrder * fap_count));
    for (Eigen::Index part = first; part < last; part += kFramesInLineOrder) {
      const Eigen::Index part_end = std::min(last, part + kFramesInLineOrder);
      for (Eigen::Index k = 0; k < fap_count; ++k) {
        const double* column = values.col(column_of_fap[static_cast<std::size_t>(k)]).data();
        for (Eigen::Index frame = part; frame < part_end; ++frame)
          lines[static_cast<std::size_t>((frame - part) * fap_count + k)] = column[frame];
      }
      for (Eigen::Index frame = part; frame < part_end; ++frame) {
        p = std::copy(mask_line.begin(), mask_line.end(), p);
        p = std::to_chars(p, p + 21, static_cast<long long>(frame)).ptr;
        const double* line = &lines[static_cast<std::size_t>((frame - part) * fap_count)];
        for (Eigen::Index k = 0; k < fap_count; ++k) {
          const double value = line[k];
          if (!std::isfinite(value) || std::abs(value) > kMaxFapMagnitude) {
            const Eigen::Index column = column_of_fap[static_cast<std::size_t>(k)];
            out.error = "cannot write FAP " + std::to_string(stream.fap_ids[static_cast<std::size_t>(column)]) +
                        " of frame " + std::to_string(frame) + " = " + FormatDouble(value) +
                        " to a .fap file: values must be finite and within +-2^31";
            return;
          }
          *p++ = ' ';
          p = std::to_chars(p, p + 11, RoundToInteger(value)).ptr;
        }
        *p++ = '\n';
      }
    }
    out.size = static_cast<std::size_t>(p - begin);
  };
  AtomicFileWriter file(path);
  file.Write(HeaderText(stream.comments, stream.name, stream.fps, values.rows()));
  for (Eigen::Index group = 0; group < values.rows(); group += threads * kFramesPerBlock) {
    core::ParallelFor(blocks.size(), threads, [&](std::size_t b) {
      const Eigen::Index first = std::min(values.rows(), group + static_cast<Eigen::Index>(b) * kFramesPerBlock);
      format(first, std::min(values.rows(), first + kFramesPerBlock), blocks[b]);
    });
    for (const Text& block : blocks) {
      if (!block.error.empty()) throw Error(block.error);
      file.Write(std::string_view(block.bytes.get(), block.size));
    }
  }
  file.Commit();
}

}  // namespace facecap::io
