// QTM TSV 3D reader and writer. The analog `_a.tsv` half lives in text_table_qtm_analog.cpp.
//
// Rules this reader follows (documented here because users meet them in error messages):
// - Header keys are all optional. Marker names come from MARKER_NAMES, else from the column header
//   (`<name> X`), else they are generated as M1, M2, …
// - Data rows hold 3·markers coordinates, optionally preceded by Frame and Time (QTM order). With a
//   column header the columns are mapped by name (extra columns such as `<name> Type` are skipped);
//   without one, 3N fields mean no Frame/Time and 3N+2 mean Frame, Time first. One trailing empty
//   field (a trailing tab) is tolerated.
// - A zero triplet (0, 0, 0) is a missing marker, as QTM writes it; so is a triplet with an empty
//   or NaN coordinate (scripts write NaN or nothing for gaps). ±Inf and text that is not a number
//   are errors naming the line and field.
// - NO_OF_FRAMES and NO_OF_MARKERS are checked against the data; a mismatch is an error (a shorter
//   file is usually a truncated export). Nothing is allocated from them.
// - Event times (EVENT name frame time) become seconds from the take's first frame: the file's
//   time minus the Time of the first data row (or (first_frame − 1) / rate without a Time column).
#include "core/io/qtm_tsv.h"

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

constexpr int kSkip = -1;
constexpr int kFrame = -2;
constexpr int kTime = -3;
// Frame numbers beyond this cannot be written back with exact times; no capture comes close.
constexpr std::int64_t kMaxFrameNumber = std::int64_t{1} << 50;

struct RawEvent {
  std::string name;
  std::optional<std::int64_t> frame;
  std::optional<double> time;
  std::uint64_t line = 0;
};

struct Header {
  std::optional<std::int64_t> frames, markers;
  std::uint64_t frames_line = 0, markers_line = 0, frequency_line = 0;
  std::optional<double> frequency;
  std::optional<std::vector<std::string>> names;
  std::uint64_t names_line = 0;
  std::vector<std::string> trajectory_types;
  std::vector<RawEvent> events;
  std::map<std::string, std::string> metadata;
  // Column header, when present: one role per column.
  std::vector<int> roles;
  std::vector<std::string> column_names;  // marker names in column order
  std::uint64_t columns_line = 0;
};

std::string Lower(std::string_view key) {
  std::string lower(key);
  for (char& c : lower)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return lower;
}

std::string JoinFrom(const std::vector<std::string_view>& fields, std::size_t first) {
  std::string joined;
  for (std::size_t i = first; i < fields.size(); ++i) {
    if (i > first) joined += '\t';
    joined += fields[i];
  }
  return joined;
}

// Drops one trailing empty field: QTM and spreadsheets often end lines with a tab.
void DropTrailingEmpty(std::vector<std::string_view>& fields) {
  if (fields.size() > 1 && fields.back().empty()) fields.pop_back();
}

void ParseColumnHeader(const std::vector<std::string_view>& fields, std::uint64_t line,
                       const std::string& source, Header& header) {
  header.columns_line = line;
  header.roles.assign(fields.size(), kSkip);
  for (std::size_t c = 0; c < fields.size(); ++c) {
    const std::string_view field = fields[c];
    if (EqualsIgnoreCase(field, "Frame")) header.roles[c] = kFrame;
    else if (EqualsIgnoreCase(field, "Time")) header.roles[c] = kTime;
    else if (field.size() >= 2 && field.substr(field.size() - 2) == " X") {
      const std::string_view name = Trim(field.substr(0, field.size() - 2));
      const auto column = [&](std::size_t offset) {
        return c + offset < fields.size() ? fields[c + offset] : std::string_view();
      };
      if (column(1) != fmt::format("{} Y", name) || column(2) != fmt::format("{} Z", name))
        throw FormatError::AtLine(source, line,
                                  fmt::format("\"{0} Y\" and \"{0} Z\" after column \"{1}\" (column {2})",
                                              name, field, c + 1));
      const int marker = static_cast<int>(header.column_names.size());
      header.roles[c] = 3 * marker;
      header.roles[c + 1] = 3 * marker + 1;
      header.roles[c + 2] = 3 * marker + 2;
      header.column_names.emplace_back(name);
      c += 2;
    }
  }
}

void ParseHeaderLine(const std::vector<std::string_view>& fields, std::uint64_t line,
                     const std::string& source, Header& header) {
  const std::string_view key = fields[0];
  const auto value = [&]() { return fields.size() > 1 ? fields[1] : std::string_view(); };
  const auto integer = [&](std::optional<std::int64_t>& out, std::uint64_t& where) {
    std::int64_t parsed = 0;
    if (!ParseInt64(value(), parsed) || parsed < 0)
      throw FormatError::AtLine(source, line, fmt::format("a count >= 0 after {} (got \"{}\")", key, value()));
    out = parsed;
    where = line;
  };
  if (key == "TOT_NO_OF_CHAN" || key == "CHANNEL_NAMES" || key == "NO_OF_CALC_CHAN")
    throw FormatError::AtLine(source, line,
                              "a QTM 3D export, but this is an analog export (_a.tsv): read it as "
                              "analog, or read the 3D .tsv beside it");
  if (key == "NO_OF_FRAMES") return integer(header.frames, header.frames_line);
  if (key == "NO_OF_MARKERS") return integer(header.markers, header.markers_line);
  if (key == "FREQUENCY") {
    // "EXT" (external timebase) or 0: the rate then comes from the Time column.
    double rate = 0;
    if (ParseDouble(value(), rate) && text::IsSaneRate(rate)) header.frequency = rate;
    header.frequency_line = line;
    header.metadata["frequency"] = std::string(value());
    return;
  }
  if (key == "MARKER_NAMES") {
    header.names.emplace();
    std::vector<std::string_view> names(fields.begin() + 1, fields.end());
    if (!names.empty() && names.back().empty()) names.pop_back();
    for (auto name : names) header.names->emplace_back(name);
    header.names_line = line;
    return;
  }
  if (key == "TRAJECTORY_TYPES") {
    header.trajectory_types.assign(fields.begin() + 1, fields.end());
    header.metadata["trajectory_types"] = JoinFrom(fields, 1);
    return;
  }
  if (key == "EVENT") {
    RawEvent event;
    event.line = line;
    event.name = fields.size() > 1 ? std::string(fields[1]) : std::string();
    std::int64_t frame = 0;
    double time = 0;
    if (fields.size() > 2 && !fields[2].empty()) {
      if (!ParseInt64(fields[2], frame))
        throw FormatError::AtLine(source, line, fmt::format("an event frame number (got \"{}\")", fields[2]));
      event.frame = frame;
    }
    if (fields.size() > 3 && !fields[3].empty()) {
      if (!ParseDouble(fields[3], time) || !text::IsSaneTime(time))
        throw FormatError::AtLine(source, line, fmt::format("an event time in seconds (got \"{}\")", fields[3]));
      event.time = time;
    }
    if (!event.frame && !event.time)
      throw FormatError::AtLine(source, line, "EVENT <name> <frame> <time>");
    header.events.push_back(std::move(event));
    return;
  }
  if (key == "TIME_STAMP") {
    header.metadata["time_stamp"] = std::string(value());
    if (fields.size() > 2) header.metadata["time_stamp_s"] = std::string(fields[2]);
    return;
  }
  // Everything else (FILE_VERSION, NO_OF_CAMERAS, DESCRIPTION, DATA_INCLUDED, NO_OF_ANALOG, …) is
  // kept as text under its lower-case key.
  header.metadata[Lower(key)] = JoinFrom(fields, 1);
}

bool IsColumnHeader(std::string_view first) {
  return EqualsIgnoreCase(first, "Frame") || first.find(' ') != std::string_view::npos;
}

// Decides the column roles for rows without a column header from the first row's field count.
std::vector<int> RolesFromFieldCount(std::size_t fields, std::optional<int> markers, std::uint64_t line,
                                     const std::string& source) {
  std::vector<int> roles;
  std::size_t leading = 0;
  if (markers) {
    const std::size_t n = 3 * static_cast<std::size_t>(*markers);
    if (fields == n + 2) leading = 2;
    else if (fields != n)
      throw FormatError::AtLine(source, line,
                                fmt::format("{} fields (3 × {} markers) or {} with Frame and Time; got {}", n,
                                            *markers, n + 2, fields));
  } else {
    if (fields % 3 == 2) leading = 2;
    else if (fields % 3 != 0)
      throw FormatError::AtLine(source, line,
                                fmt::format("3 fields per marker, optionally after Frame and Time; got {} "
                                            "fields, which fits neither",
                                            fields));
  }
  if (leading == 2) roles = {kFrame, kTime};
  for (std::size_t i = 0; i + leading < fields; ++i) roles.push_back(static_cast<int>(i));
  return roles;
}

[[noreturn]] void BadField(const std::string& source, std::uint64_t line, std::size_t column, const char* p,
                           const char* end) {
  const char* stop = p;
  while (stop != end && *stop != '\t' && !text::IsLineEnd(*stop) && stop - p < 24) ++stop;
  const std::string_view near(p, static_cast<std::size_t>(stop - p));
  const bool comma = near.find(',') != std::string_view::npos;
  throw FormatError::AtLine(
      source, line,
      fmt::format("a number in field {} (near \"{}\"){}", column + 1, near,
                  comma ? "; decimal commas are not supported: export with '.' as the decimal separator" : ""));
}

}  // namespace

bool SniffQtmTsv(std::span<const std::uint8_t> head) {
  std::string_view text(reinterpret_cast<const char*>(head.data()), head.size());
  text = StripUtf8Bom(text);
  for (std::string_view key : {"FILE_VERSION\t", "NO_OF_FRAMES\t", "NO_OF_CAMERAS\t", "NO_OF_MARKERS\t"})
    if (StartsWith(text, key)) return true;
  return false;
}

core::Take ParseQtmTsv(std::string_view input, const std::string& source) {
  const std::string_view body = StripUtf8Bom(input);
  const char* p = body.data();
  const char* const end = body.data() + body.size();
  Header header;
  std::uint64_t line = 0;
  std::vector<std::string_view> fields;

  // Header: key lines and an optional column header, up to the first line that starts with a number.
  while (p != end) {
    const char* line_end = text::LineEnd(p, end);
    const std::string_view text_line(p, static_cast<std::size_t>(line_end - p));
    if (Trim(text_line).empty()) {
      ++line;
      p = text::NextLine(p, end);
      continue;
    }
    text::SplitTabs(text_line, fields);
    if (text::StartsDataRow(fields[0])) break;
    ++line;
    if (IsColumnHeader(fields[0])) {
      if (header.columns_line != 0)
        throw FormatError::AtLine(source, line, fmt::format("data rows (a second column header was found; the "
                                                            "first is on line {})", header.columns_line));
      DropTrailingEmpty(fields);
      ParseColumnHeader(fields, line, source, header);
    } else {
      ParseHeaderLine(fields, line, source, header);
    }
    p = text::NextLine(p, end);
  }

  // Marker names and the row layout.
  std::vector<std::string> names;
  if (header.names) names = *header.names;
  if (header.markers && header.names && static_cast<std::int64_t>(names.size()) != *header.markers)
    throw FormatError::AtLine(source, header.names_line,
                              fmt::format("{} marker names (NO_OF_MARKERS on line {}); got {}", *header.markers,
                                          header.markers_line, names.size()));
  std::vector<int> roles;
  std::size_t expected_fields = 0;
  if (header.columns_line != 0) {
    if (header.names && header.column_names.size() != names.size())
      throw FormatError::AtLine(source, header.columns_line,
                                fmt::format("X/Y/Z columns for the {} markers of MARKER_NAMES; got {}",
                                            names.size(), header.column_names.size()));
    if (header.markers && static_cast<std::int64_t>(header.column_names.size()) != *header.markers)
      throw FormatError::AtLine(source, header.columns_line,
                                fmt::format("X/Y/Z columns for NO_OF_MARKERS = {}; got {}", *header.markers,
                                            header.column_names.size()));
    for (std::size_t m = 0; m < names.size(); ++m)
      if (names[m] != header.column_names[m])
        throw FormatError::AtLine(source, header.columns_line,
                                  fmt::format("columns for marker \"{}\" (MARKER_NAMES) at marker {}; got \"{}\"",
                                              names[m], m + 1, header.column_names[m]));
    if (!header.names) names = header.column_names;
    roles = header.roles;
  } else if (p != end) {
    const std::string_view first_row(p, static_cast<std::size_t>(text::LineEnd(p, end) - p));
    SplitInto(first_row, '\t', fields);
    DropTrailingEmpty(fields);
    std::optional<int> markers;
    if (header.names) markers = static_cast<int>(names.size());
    else if (header.markers) {
      if (*header.markers > static_cast<std::int64_t>(fields.size()))
        throw FormatError::AtLine(source, line + 1,
                                  fmt::format("3 × {} fields (NO_OF_MARKERS); got {}", *header.markers, fields.size()));
      markers = static_cast<int>(*header.markers);
    }
    roles = RolesFromFieldCount(fields.size(), markers, line + 1, source);
  } else if (!header.names) {
    throw FormatError::AtLine(source, line + 1, "marker data: the file has neither MARKER_NAMES, a column "
                                                "header nor data rows");
  }
  expected_fields = roles.size();
  int marker_count = static_cast<int>(names.size());
  if (!header.names && header.columns_line == 0) {
    marker_count = static_cast<int>(std::count_if(roles.begin(), roles.end(), [](int r) { return r >= 0; }) / 3);
    for (int m = 0; m < marker_count; ++m) names.push_back(fmt::format("M{}", m + 1));
  }
  const bool has_frame = std::find(roles.begin(), roles.end(), kFrame) != roles.end();
  const bool has_time = std::find(roles.begin(), roles.end(), kTime) != roles.end();

  // Rows. Sized from the lines actually present, capped by what the bytes can hold (a row needs at
  // least one byte per field), so a lying header cannot make us allocate.
  const std::int64_t bytes_left = end - p;
  std::int64_t capacity = text::CountNonEmptyLines(p, end);
  if (expected_fields > 0) capacity = std::min<std::int64_t>(capacity, bytes_left / static_cast<std::int64_t>(expected_fields) + 1);
  core::Take take(names, capacity, 0.0);
  const int coords = 3 * marker_count;
  std::int64_t rows = 0, first_frame = 1, previous_frame = 0;
  double first_time = 0, last_time = 0;
  while (p != end) {
    if (text::IsLineEnd(*p)) {  // blank line
      ++line;
      p = text::NextLine(p, end);
      continue;
    }
    ++line;
    if (expected_fields == 0)
      throw FormatError::AtLine(source, line, "no data rows: the header declares no markers");
    if (rows == take.frame_count()) take.ResizeFrames(std::max<std::int64_t>(16, rows * 2));
    float* row = take.positions.row(rows).data();
    std::size_t column = 0;
    while (true) {
      const int role = roles[column];
      Field status = Field::kValue;
      if (role >= 0) {
        status = text::ScanNumber(p, end, row[role]);
        if (status == Field::kEmpty) row[role] = std::numeric_limits<float>::quiet_NaN();
      } else if (role == kFrame) {
        std::int64_t frame = 0;
        status = text::ScanNumber(p, end, frame);
        if (status == Field::kValue) {
          if (frame < -kMaxFrameNumber || frame > kMaxFrameNumber)
            throw FormatError::AtLine(source, line, fmt::format("a frame number within ±2^50; got {}", frame));
          if (rows == 0) first_frame = frame;
          else if (frame != previous_frame + 1)
            throw FormatError::AtLine(source, line, fmt::format("frame {} after frame {} (frame numbers must "
                                                                "increase by one)", frame, previous_frame));
          previous_frame = frame;
        }
      } else if (role == kTime) {
        double time = 0;
        status = text::ScanNumber(p, end, time);
        if (status == Field::kValue) {
          if (!text::IsSaneTime(time))
            throw FormatError::AtLine(source, line, fmt::format("a Time within ±1e12 s in field {}", column + 1));
          if (rows == 0) first_time = time;
          last_time = time;
        }
      } else {
        text::SkipField(p, end);
      }
      if (status == Field::kBad || (status == Field::kEmpty && role < 0 && role != kSkip)) [[unlikely]]
        BadField(source, line, column, p, end);
      ++column;
      if (text::AtLineEnd(p, end)) break;
      ++p;  // the tab
      if (column == expected_fields) {
        if (text::AtLineEnd(p, end)) break;  // one trailing tab
        throw FormatError::AtLine(source, line, fmt::format("{} fields; the row has more", expected_fields));
      }
    }
    if (column != expected_fields)
      throw FormatError::AtLine(source, line, fmt::format("{} fields; got {}", expected_fields, column));
    // Missing rule: zero triplets and triplets with an empty or NaN coordinate; Inf is an error.
    std::uint8_t* flags = take.flags.row(rows).data();
    for (int i = 0; i < coords; i += 3) {
      const float x = row[i], y = row[i + 1], z = row[i + 2];
      if (std::isnan(x) || std::isnan(y) || std::isnan(z) || (x == 0 && y == 0 && z == 0)) {
        row[i] = row[i + 1] = row[i + 2] = std::numeric_limits<float>::quiet_NaN();
        flags[i / 3] = 0;
      } else if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
        throw FormatError::AtLine(source, line, fmt::format("finite coordinates for marker \"{}\"", names[i / 3]));
      } else {
        flags[i / 3] = core::kMeasured;
      }
    }
    ++rows;
    p = text::NextLine(p, end);
  }
  take.ResizeFrames(rows);

  // Counts, rate, events.
  if (header.frames && *header.frames != rows)
    throw FormatError::AtLine(source, header.frames_line,
                              fmt::format("NO_OF_FRAMES = {} data rows; the file holds {} (ending at line {}). A "
                                          "truncated export? Fix or delete the NO_OF_FRAMES line to read the rows "
                                          "that are there",
                                          *header.frames, rows, line));
  take.first_frame = has_frame && rows > 0 ? first_frame : 1;
  if (header.frequency) take.rate_hz = *header.frequency;
  else if (has_time && rows >= 2 && last_time > first_time)
    take.rate_hz = text::RateFromTimes(rows, first_time, last_time);
  if (!text::IsSaneRate(take.rate_hz))
    throw FormatError::AtLine(source, std::max<std::uint64_t>(header.frequency_line, 1),
                              "FREQUENCY (1e-6 to 1e9 Hz), or a Time column with two rows or more, to know the frame rate");
  const double time_origin = has_time && rows > 0 ? first_time : static_cast<double>(take.first_frame - 1) / take.rate_hz;
  for (const RawEvent& raw : header.events) {
    core::Event event;
    event.name = raw.name;
    event.time_s = raw.time ? *raw.time - time_origin
                            : (static_cast<double>(*raw.frame) - static_cast<double>(take.first_frame)) / take.rate_hz;
    // A frame-only event's time comes from its frame number; it must be a time the file (and our
    // writer, which writes it back as seconds) can hold.
    if (!text::IsSaneTime(event.time_s) || !text::IsSaneTime(event.time_s + time_origin))
      throw FormatError::AtLine(source, raw.line,
                                "an event frame number whose time (frame / FREQUENCY) is a sane number of seconds");
    take.events.push_back(std::move(event));
  }
  // TRAJECTORY_TYPES says whole trajectories were gap-filled or virtual: mark their samples so.
  for (std::size_t m = 0; m < header.trajectory_types.size() && m < names.size(); ++m) {
    const std::string_view type = header.trajectory_types[m];
    if (type == "Gap-filled" || type == "Virtual")
      for (std::int64_t f = 0; f < rows; ++f)
        if (take.flags(f, static_cast<int>(m)) != 0) take.flags(f, static_cast<int>(m)) = core::kFilled;
  }
  take.metadata = std::move(header.metadata);
  return take;
}

core::Take ReadQtmTsv(const std::filesystem::path& path) {
  core::Take take = ParseQtmTsv(ReadFileBytes(path), path.string());
  const std::filesystem::path sibling = path.parent_path() / (path.stem().string() + "_a.tsv");
  std::error_code error;
  if (std::filesystem::is_regular_file(sibling, error)) take.analog = ReadQtmAnalogTsv(sibling);
  return take;
}

std::string SerializeQtmTsv(const core::Take& take) {
  if (!(take.rate_hz > 0) || !std::isfinite(take.rate_hz))
    throw Error(fmt::format("cannot write QTM TSV: the take's rate {} Hz must be > 0", take.rate_hz));
  const int markers = take.marker_count();
  const std::int64_t frames = take.frame_count();
  text::Builder out(static_cast<std::size_t>(frames) * (static_cast<std::size_t>(markers) * 30 + 40) + 4096);
  const auto meta = [&](const char* key, std::string_view fallback) -> std::string_view {
    const auto it = take.metadata.find(key);
    return it != take.metadata.end() ? std::string_view(it->second) : fallback;
  };
  const auto key_line = [&](std::string_view key, std::string_view value) {
    out.Put(key);
    out.Put('\t');
    out.PutFieldText(value);
    out.Put("\n");
  };
  const auto number_line = [&](std::string_view key, double value) {
    out.Put(key);
    out.Reserve(text::Builder::kNumberBytes + 1);
    out.Put('\t');
    out.PutDouble(value);
    out.Put('\n');
  };
  // Counts are integers: the reader (and QTM) parse them as such.
  const auto count_line = [&](std::string_view key, std::int64_t value) {
    out.Put(key);
    out.Reserve(text::Builder::kNumberBytes + 1);
    out.Put('\t');
    out.PutInt(value);
    out.Put('\n');
  };
  std::int64_t cameras = 0;
  ParseInt64(meta("no_of_cameras", "0"), cameras);
  const double analog_rate = take.analog.empty() ? 0.0 : take.analog.front().rate_hz;
  key_line("FILE_VERSION", "2.0.0");
  count_line("NO_OF_FRAMES", frames);
  count_line("NO_OF_CAMERAS", cameras);
  count_line("NO_OF_MARKERS", markers);
  number_line("FREQUENCY", take.rate_hz);
  count_line("NO_OF_ANALOG", static_cast<std::int64_t>(take.analog.size()));
  number_line("ANALOG_FREQUENCY", analog_rate);
  key_line("DESCRIPTION", meta("description", "--"));
  out.Put("TIME_STAMP\t");
  out.PutFieldText(meta("time_stamp", ""));
  out.Put('\t');
  out.PutFieldText(meta("time_stamp_s", "0"));
  out.Put('\n');
  key_line("DATA_INCLUDED", "3D");
  const double time_origin = static_cast<double>(take.first_frame - 1) / take.rate_hz;
  for (const core::Event& event : take.events) {
    out.Put("EVENT\t");
    out.PutFieldText(event.name);
    const double frame = std::floor(event.time_s * take.rate_hz + 0.5) + static_cast<double>(take.first_frame);
    out.Reserve(2 * text::Builder::kNumberBytes + 2);
    out.Put('\t');
    out.PutInt(std::isfinite(frame) && std::abs(frame) < 9e15 ? static_cast<std::int64_t>(frame) : 0);
    out.Put('\t');
    out.PutDouble(event.time_s + time_origin);
    out.Put('\n');
  }
  out.Put("MARKER_NAMES");
  // Empty names would vanish from the header (trimmed, or dropped as a trailing field): number them.
  std::vector<std::string> names = take.marker_names;
  for (int m = 0; m < markers; ++m)
    if (Trim(names[m]).empty()) names[m] = fmt::format("M{}", m + 1);
  for (const auto& name : names) {
    out.Put('\t');
    out.PutFieldText(name);
  }
  out.Put("\nTRAJECTORY_TYPES");
  for (int m = 0; m < markers; ++m) {
    bool measured = false, filled = false;
    for (std::int64_t f = 0; f < frames && !(measured && filled); ++f) {
      if (!take.IsPresent(f, m)) continue;
      if (take.flags(f, m) & core::kFilled) filled = true;
      else measured = true;
    }
    out.Put(filled && !measured ? "\tGap-filled" : filled ? "\tMixed" : "\tMeasured");
  }
  out.Put("\nFrame\tTime");
  for (const auto& name : names)
    for (const char* axis : {" X", " Y", " Z"}) {
      out.Put('\t');
      out.PutFieldText(name);
      out.Put(axis);
    }
  out.Put('\n');
  const std::size_t row_bytes = static_cast<std::size_t>(3 * markers + 2) * (text::Builder::kNumberBytes + 1) + 2;
  for (std::int64_t f = 0; f < frames; ++f) {
    out.Reserve(row_bytes);
    out.PutInt(take.first_frame + f);
    out.Put('\t');
    out.PutDouble(static_cast<double>(take.first_frame - 1 + f) / take.rate_hz);
    // QTM writes a missing marker as zeros
    out.PutMarkerRow(take.positions.row(f).data(), take.marker_names, "\t0.000\t0.000\t0.000", "QTM TSV", take.first_frame + f);
    out.Put('\n');
  }
  return out.Finish();
}

void WriteQtmTsv(const core::Take& take, const std::filesystem::path& path) {
  WriteFileAtomically(path, SerializeQtmTsv(take));
  // A stale `_a.tsv` from an earlier write is left alone: deleting user files is not ours to do.
  if (!take.analog.empty())
    WriteFileAtomically(path.parent_path() / (path.stem().string() + "_a.tsv"), SerializeQtmAnalogTsv(take));
}

}  // namespace facecap::io
