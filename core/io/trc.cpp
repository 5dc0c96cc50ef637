// TRC reader and writer.
//
// Rules this reader follows:
// - Lines 1–3 are `PathFileType …`, the key line (DataRate CameraRate NumFrames NumMarkers Units
//   OrigDataRate OrigDataStartFrame OrigNumFrames, any order, any subset) and its values; line 4 is
//   `Frame# Time <names…>` (names are the non-empty fields after the first two); the coordinate
//   label line (X1 Y1 Z1 …) and blank lines before the first row are skipped.
// - Fields are tab-separated; a line without any tab is split on runs of spaces (space-separated
//   files seen in the wild cannot leave fields empty, so they can only drop trailing markers).
// - A marker is missing when any of its three fields is empty or NaN (OpenSim writes NaN) or when
//   the row ends before it. ±Inf and text that is not a number are errors naming the line.
// - Markers = max(names, widest row): some exporters (Gait.trc) write unnamed markers after the
//   named ones; they are kept as "M<index>" rather than dropped. NumMarkers is kept as metadata
//   only, since such files get it wrong; NumFrames must match the rows (a mismatch usually means
//   a truncated file).
// - Units mm, cm, dm, m or in are converted to millimetres (the unit of core::Take); the file's
//   unit is kept in metadata["units"]. A missing Units key means mm.
#include "core/io/trc.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/text_table.h"

namespace facecap::io {
namespace {

using text::Field;

constexpr std::int64_t kMaxFrameNumber = std::int64_t{1} << 50;
// Short rows (trailing markers missing) cost nothing in the text but a full row in memory; cap the
// matrix at this many coordinates per input byte so memory stays a small multiple of the file.
constexpr std::int64_t kCoordinatesPerByte = 4;

void SplitLine(std::string_view line, std::vector<std::string_view>& fields) {
  if (line.find('\t') != std::string_view::npos) text::SplitTabs(line, fields);
  else SplitWhitespaceInto(line, fields);
}

std::optional<double> UnitToMillimetres(std::string_view unit) {
  if (unit.empty() || EqualsIgnoreCase(unit, "mm")) return 1.0;
  if (EqualsIgnoreCase(unit, "cm")) return 10.0;
  if (EqualsIgnoreCase(unit, "dm")) return 100.0;
  if (EqualsIgnoreCase(unit, "m")) return 1000.0;
  if (EqualsIgnoreCase(unit, "in")) return 25.4;
  return std::nullopt;
}

// Fields of a data line after trailing empty fields are dropped (lines often end with a tab).
std::int64_t CountFields(const char* p, const char* line_end) {
  const char* stop = line_end;
  while (stop != p && (stop[-1] == '\t' || stop[-1] == ' ')) --stop;
  if (stop == p) return 0;
  if (std::memchr(p, '\t', static_cast<std::size_t>(line_end - p)))
    return std::count(p, stop, '\t') + 1;
  std::int64_t tokens = 0;
  for (const char* q = p; q != stop;) {
    while (q != stop && *q == ' ') ++q;
    if (q == stop) break;
    ++tokens;
    while (q != stop && *q != ' ') ++q;
  }
  return tokens;
}

struct Row {
  std::int64_t frame = 0;
  double time = 0;
};

}  // namespace

bool SniffTrc(std::span<const std::uint8_t> head) {
  const std::string_view text(reinterpret_cast<const char*>(head.data()), head.size());
  return StartsWith(StripUtf8Bom(text), "PathFileType");
}

core::Take ParseTrc(std::string_view input, const std::string& source) {
  const std::string_view body = StripUtf8Bom(input);
  const char* p = body.data();
  const char* const end = p + body.size();
  std::uint64_t line = 0;
  std::vector<std::string_view> fields;
  const auto next_line = [&](const char* what) {
    if (p == end)
      throw FormatError::AtLine(source, line + 1,
                                fmt::format("{} (the file ends {})", what, line == 0 ? "before it: it is empty" : "here"));
    const std::string_view text_line(p, static_cast<std::size_t>(text::LineEnd(p, end) - p));
    p = text::NextLine(p, end);
    ++line;
    SplitLine(text_line, fields);
  };

  core::Take take;
  next_line("a TRC header starting with PathFileType");
  if (fields.empty() || fields[0] != "PathFileType")
    throw FormatError::AtLine(source, line, "a TRC header starting with PathFileType");
  if (fields.size() > 1) take.metadata["path_file_type"] = std::string(fields[1]);
  if (fields.size() > 3) take.metadata["trc_file_name"] = std::string(fields[3]);

  next_line("the TRC key line (DataRate CameraRate NumFrames NumMarkers Units …)");
  const std::vector<std::string> keys(fields.begin(), fields.end());
  next_line("the values of the TRC key line");
  std::map<std::string, std::string, std::less<>> header;
  for (std::size_t i = 0; i < keys.size() && i < fields.size(); ++i)
    if (!keys[i].empty()) header[keys[i]] = std::string(fields[i]);
  const auto value = [&](std::string_view key) -> std::string_view {
    const auto it = header.find(key);
    return it == header.end() ? std::string_view() : std::string_view(it->second);
  };
  const std::uint64_t values_line = line;
  const std::string_view units = value("Units");
  const std::optional<double> scale = UnitToMillimetres(units);
  if (!scale)
    throw FormatError::AtLine(source, values_line, fmt::format("Units mm, cm, dm, m or in; got \"{}\"", units));
  take.metadata["units"] = units.empty() ? "mm" : std::string(units);
  static constexpr std::pair<const char*, const char*> kKept[] = {
      {"CameraRate", "camera_rate"},       {"NumMarkers", "num_markers"},        {"OrigDataRate", "orig_data_rate"},
      {"OrigDataStartFrame", "orig_data_start_frame"}, {"OrigNumFrames", "orig_num_frames"}};
  for (const auto& [key, meta] : kKept)
    if (!value(key).empty()) take.metadata[meta] = std::string(value(key));

  next_line("the marker name line (Frame# Time <names…>)");
  if (fields.empty() || !(EqualsIgnoreCase(fields[0], "Frame#") || EqualsIgnoreCase(fields[0], "Frame")))
    throw FormatError::AtLine(source, line, "the marker name line starting with Frame#");
  for (std::size_t i = 2; i < fields.size(); ++i)
    if (!fields[i].empty()) take.marker_names.emplace_back(fields[i]);

  // Skip the X1 Y1 Z1 line and blank lines up to the first row.
  while (p != end) {
    const std::string_view text_line(p, static_cast<std::size_t>(text::LineEnd(p, end) - p));
    const std::string_view trimmed = Trim(text_line);
    if (!trimmed.empty() && text::StartsDataRow(trimmed)) break;
    p = text::NextLine(p, end);
    ++line;
  }

  // Pass 1: rows and the widest row, so the matrix is allocated once at its true size.
  std::int64_t rows = 0, widest = 0;
  for (const char* q = p; q != end; q = text::NextLine(q, end)) {
    const char* line_end = text::LineEnd(q, end);
    const std::int64_t count = CountFields(q, line_end);
    if (count == 0) continue;
    ++rows;
    widest = std::max(widest, count / 3);  // ceil((count − Frame# − Time) / 3)
  }
  const int markers = static_cast<int>(std::max<std::int64_t>(static_cast<std::int64_t>(take.marker_names.size()), widest));
  if (static_cast<double>(rows) * 3.0 * markers >
      static_cast<double>(kCoordinatesPerByte) * static_cast<double>(body.size()) + 65536.0)
    throw FormatError::AtLine(source, line + 1,
                              fmt::format("rows of similar width: {} rows × {} markers is too much for a {} byte "
                                          "file (most rows are far shorter than the widest)",
                                          rows, markers, body.size()));
  for (int m = static_cast<int>(take.marker_names.size()); m < markers; ++m)
    take.marker_names.push_back(fmt::format("M{}", m + 1));
  take.ResizeFrames(rows);

  // Pass 2: values.
  const double factor = *scale;
  std::int64_t row = 0;
  Row first, last;
  std::vector<std::string_view> tokens;
  while (p != end) {
    ++line;
    const char* line_end = text::LineEnd(p, end);
    if (CountFields(p, line_end) == 0) {
      p = text::NextLine(p, end);
      continue;
    }
    float* xyz = take.positions.row(row).data();
    Row current;
    const auto bad = [&](std::size_t field, const char* expected) {
      throw FormatError::AtLine(source, line, fmt::format("{} in field {}", expected, field + 1));
    };
    const auto coordinate = [&](std::size_t field, std::string_view token, float& out) {
      // Whitespace-separated rows arrive here as tokens; tab rows are scanned in place below.
      double v = 0;
      if (token.empty()) out = std::numeric_limits<float>::quiet_NaN();
      else if (ParseDouble(token, v)) out = static_cast<float>(v * factor);
      else bad(field, "a number (decimal commas are not supported)");
    };
    std::size_t used = 0;  // coordinate fields seen
    if (std::memchr(p, '\t', static_cast<std::size_t>(line_end - p))) {
      double frame = 0;
      if (text::ScanNumber(p, end, frame) != Field::kValue) bad(0, "a frame number");
      if (!std::isfinite(frame) || std::abs(frame) > static_cast<double>(kMaxFrameNumber) || frame != std::floor(frame))
        bad(0, "an integer frame number within ±2^50");
      current.frame = static_cast<std::int64_t>(frame);
      if (text::AtLineEnd(p, end)) bad(1, "a time");
      ++p;
      if (text::ScanNumber(p, end, current.time) != Field::kValue || !text::IsSaneTime(current.time))
        bad(1, "a time within ±1e12 s");
      while (!text::AtLineEnd(p, end)) {
        ++p;  // the tab
        if (used == static_cast<std::size_t>(3 * markers)) {  // only empty fields may follow
          if (!text::TakeField(p, end).empty()) bad(used + 2, "nothing after the last marker");
          continue;
        }
        float& out = xyz[used];
        Field status;
        if (factor == 1.0) {
          status = text::ScanNumber(p, end, out);
        } else {
          double v = 0;
          status = text::ScanNumber(p, end, v);
          out = static_cast<float>(v * factor);
        }
        if (status == Field::kBad) bad(used + 2, "a number (decimal commas are not supported)");
        if (status == Field::kEmpty) out = std::numeric_limits<float>::quiet_NaN();
        ++used;
      }
    } else {
      SplitWhitespaceInto(std::string_view(p, static_cast<std::size_t>(line_end - p)), tokens);
      double frame = 0;
      if (!ParseDouble(tokens[0], frame) || !std::isfinite(frame) || frame != std::floor(frame) ||
          std::abs(frame) > static_cast<double>(kMaxFrameNumber))
        bad(0, "an integer frame number within ±2^50");
      current.frame = static_cast<std::int64_t>(frame);
      if (tokens.size() < 2 || !ParseDouble(tokens[1], current.time) || !text::IsSaneTime(current.time))
        bad(1, "a time within ±1e12 s");
      for (std::size_t i = 2; i < tokens.size() && used < static_cast<std::size_t>(3 * markers); ++i, ++used)
        coordinate(i, tokens[i], xyz[used]);
    }
    for (std::size_t i = used; i < static_cast<std::size_t>(3 * markers); ++i)
      xyz[i] = std::numeric_limits<float>::quiet_NaN();
    for (int m = 0; m < markers; ++m) {
      float* v = xyz + 3 * m;
      if (std::isnan(v[0]) || std::isnan(v[1]) || std::isnan(v[2])) {
        v[0] = v[1] = v[2] = std::numeric_limits<float>::quiet_NaN();
        take.flags(row, m) = 0;
      } else if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) {
        throw FormatError::AtLine(source, line, fmt::format("finite coordinates for marker \"{}\" (in {} they are "
                                                            "too large or infinite)", take.marker_names[m],
                                                            take.metadata["units"]));
      } else {
        take.flags(row, m) = core::kMeasured;
      }
    }
    if (row == 0) first = current;
    else if (current.frame != last.frame + 1)
      throw FormatError::AtLine(source, line, fmt::format("frame {} after frame {} (frame numbers must increase "
                                                          "by one)", current.frame, last.frame));
    last = current;
    ++row;
    p = text::NextLine(p, end);
  }

  std::int64_t declared_frames = 0;
  if (!value("NumFrames").empty() && (!ParseInt64(value("NumFrames"), declared_frames) || declared_frames != rows))
    throw FormatError::AtLine(source, values_line,
                              fmt::format("NumFrames = \"{}\" rows; the file holds {} (ending at line {}). A "
                                          "truncated file? Fix NumFrames to read the rows that are there",
                                          value("NumFrames"), rows, line));
  take.first_frame = rows > 0 ? first.frame : 1;
  double rate = 0;
  if (ParseDouble(value("DataRate"), rate) && text::IsSaneRate(rate)) take.rate_hz = rate;
  else if (rows >= 2 && last.time > first.time) take.rate_hz = text::RateFromTimes(rows, first.time, last.time);
  if (!text::IsSaneRate(take.rate_hz))
    throw FormatError::AtLine(source, values_line, "a DataRate of 1e-6 to 1e9 Hz (or a Time column) to know the frame rate");
  // Times are written back from frame numbers ((frame − 1) / rate): they must stay sane too.
  const double last_frame_s = static_cast<double>(take.first_frame - 1 + std::max<std::int64_t>(rows, 1)) / take.rate_hz;
  if (!text::IsSaneTime(static_cast<double>(take.first_frame - 1) / take.rate_hz) || !text::IsSaneTime(last_frame_s))
    throw FormatError::AtLine(source, values_line,
                              "frame numbers whose times (frame / DataRate) are within ±1e12 s");
  return take;
}

core::Take ReadTrc(const std::filesystem::path& path) { return ParseTrc(ReadFileBytes(path), path.string()); }

std::string SerializeTrc(const core::Take& take, const std::string& file_name) {
  if (!(take.rate_hz > 0) || !std::isfinite(take.rate_hz))
    throw Error(fmt::format("cannot write TRC: the take's rate {} Hz must be > 0", take.rate_hz));
  const int markers = take.marker_count();
  const std::int64_t frames = take.frame_count();
  text::Builder out(static_cast<std::size_t>(frames) * (static_cast<std::size_t>(markers) * 30 + 40) + 4096);
  const auto meta_number = [&](const char* key, double fallback) {
    const auto it = take.metadata.find(key);
    double parsed = 0;
    return it != take.metadata.end() && ParseDouble(it->second, parsed) && std::isfinite(parsed) ? parsed : fallback;
  };
  out.Put("PathFileType\t4\t(X/Y/Z)\t");
  out.PutFieldText(file_name);
  out.Put("\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n");
  out.Reserve(8 * (text::Builder::kNumberBytes + 1));
  out.PutDouble(take.rate_hz);
  out.Put('\t');
  out.PutDouble(meta_number("camera_rate", take.rate_hz));
  out.Put('\t');
  out.PutInt(frames);
  out.Put('\t');
  out.PutInt(markers);
  out.Put("\tmm\t");
  out.PutDouble(meta_number("orig_data_rate", take.rate_hz));
  out.Put('\t');
  out.PutDouble(meta_number("orig_data_start_frame", static_cast<double>(take.first_frame)));
  out.Put('\t');
  out.PutDouble(meta_number("orig_num_frames", static_cast<double>(frames)));
  out.Put("\nFrame#\tTime");
  for (int m = 0; m < markers; ++m) {
    out.Put('\t');
    // An empty name would vanish (names are the non-empty fields): name it by its index instead.
    if (Trim(take.marker_names[m]).empty()) out.Put(fmt::format("M{}", m + 1));
    else out.PutFieldText(take.marker_names[m]);
    out.Put("\t\t");
  }
  out.Put("\n\t");
  for (int m = 0; m < markers; ++m) out.Put(fmt::format("\tX{0}\tY{0}\tZ{0}", m + 1));
  out.Put("\n\n");
  const std::size_t row_bytes = static_cast<std::size_t>(3 * markers + 2) * (text::Builder::kNumberBytes + 1) + 2;
  for (std::int64_t f = 0; f < frames; ++f) {
    out.Reserve(row_bytes);
    out.PutInt(take.first_frame + f);
    out.Put('\t');
    out.PutDouble(static_cast<double>(take.first_frame - 1 + f) / take.rate_hz);
    // a missing marker is three empty fields
    out.PutMarkerRow(take.positions.row(f).data(), take.marker_names, "\t\t\t", "TRC", take.first_frame + f);
    out.Put('\n');
  }
  return out.Finish();
}

void WriteTrc(const core::Take& take, const std::filesystem::path& path) {
  WriteFileAtomically(path, SerializeTrc(take, path.filename().string()));
}

}  // namespace facecap::io
