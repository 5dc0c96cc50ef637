// Motive CSV reader (rules in motive_csv.h).
#include "core/io/motive_csv.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <vector>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/text_table.h"

namespace facecap::io {
namespace {

constexpr std::string_view kMagic = "Format Version,";

// One CSV line into cells; double-quoted cells may hold commas and "" for a quote.
std::vector<std::string> SplitCsv(std::string_view line) {
  std::vector<std::string> cells(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cells.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cells.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      cells.emplace_back();
    } else {
      cells.back() += c;
    }
  }
  for (auto& cell : cells) cell = std::string(Trim(cell));
  return cells;
}

std::optional<double> ParseDouble(std::string_view text) {
  text = Trim(text);
  if (text.empty()) return std::nullopt;
  if (text.front() == '+') text.remove_prefix(1);
  double value = 0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size()) return std::nullopt;
  return value;
}

std::optional<double> UnitToMillimetres(const std::string& unit) {
  if (EqualsIgnoreCase(unit, "Meters") || EqualsIgnoreCase(unit, "Metres") || EqualsIgnoreCase(unit, "m")) return 1000.0;
  if (EqualsIgnoreCase(unit, "Centimeters") || EqualsIgnoreCase(unit, "Centimetres") || EqualsIgnoreCase(unit, "cm"))
    return 10.0;
  if (EqualsIgnoreCase(unit, "Millimeters") || EqualsIgnoreCase(unit, "Millimetres") || EqualsIgnoreCase(unit, "mm"))
    return 1.0;
  return std::nullopt;
}

struct Lines {
  std::string_view text;
  std::size_t pos = 0;
  std::uint64_t number = 0;  // of the line last returned, 1-based
  bool Next(std::string_view& line) {
    if (pos >= text.size()) return false;
    const char* begin = text.data() + pos;
    const char* end = text.data() + text.size();
    const char* line_end = text::LineEnd(begin, end);
    line = std::string_view(begin, static_cast<std::size_t>(line_end - begin));
    pos = static_cast<std::size_t>(text::NextLine(begin, end) - text.data());
    ++number;
    return true;
  }
};

}  // namespace

bool SniffMotiveCsv(std::span<const std::uint8_t> head) {
  std::string_view text(reinterpret_cast<const char*>(head.data()), head.size());
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  return text.substr(0, kMagic.size()) == kMagic;
}

core::Take ReadMotiveCsv(const std::filesystem::path& path) { return ParseMotiveCsv(ReadFileBytes(path), path.string()); }

core::Take ParseMotiveCsv(std::string_view text, const std::string& source_name) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  Lines lines{text};
  std::string_view line;
  if (!lines.Next(line) || line.substr(0, kMagic.size()) != kMagic)
    throw FormatError::AtLine(source_name, 1, "a Motive CSV header starting \"Format Version,\"");
  // Line 1: key,value pairs.
  std::map<std::string, std::string> header;
  {
    const auto cells = SplitCsv(line);
    for (std::size_t i = 0; i + 1 < cells.size(); i += 2)
      if (!cells[i].empty()) header[cells[i]] = cells[i + 1];
  }
  // The column header rows, found by their labels; a blank line may precede them.
  std::vector<std::string> types, names, kinds, axes;
  while (lines.Next(line)) {
    if (Trim(line).empty()) continue;
    auto cells = SplitCsv(line);
    // The labels stand in the second cell (first cell empty); some exports put them first.
    const std::string label = cells[0].empty() && cells.size() > 1 ? cells[1] : cells[0];
    if (label == "Frame") {
      axes = std::move(cells);
      break;
    }
    if (label == "Type") types = std::move(cells);
    else if (label == "Name") names = std::move(cells);
    else if (label == "ID") continue;
    else if (label.empty()) kinds = std::move(cells);
    else
      throw FormatError::AtLine(source_name, lines.number,
                                "a column header row (\",Type\", \",Name\", \",ID\", the Position/Rotation row or "
                                "\"Frame,Time\")");
  }
  if (axes.empty()) throw FormatError::AtLine(source_name, lines.number, "the \"Frame,Time (Seconds),X,Y,Z…\" row");
  if (types.empty() || names.empty() || kinds.empty())
    throw FormatError::AtLine(source_name, lines.number, "the Type, Name and Position/Rotation rows before \"Frame\"");
  const std::uint64_t axes_line = lines.number;

  const auto cell = [](const std::vector<std::string>& row, std::size_t c) {
    return c < row.size() ? row[c] : std::string();
  };
  // Markers: three consecutive Position columns X, Y, Z of one Marker or Rigid Body Marker.
  struct Column {
    std::size_t x = 0;  // first of the three cells
  };
  std::vector<Column> columns;
  std::vector<std::string> marker_names;
  std::string rigid_bodies;
  std::size_t last_cell = 1;
  for (std::size_t c = 2; c < axes.size(); ++c) {
    const std::string type = cell(types, c);
    if (type == "Rigid Body" && cell(axes, c) == "X" && cell(kinds, c) == "Position") {
      rigid_bodies += (rigid_bodies.empty() ? "" : ",") + cell(names, c);
      continue;
    }
    if ((type != "Marker" && type != "Rigid Body Marker") || cell(kinds, c) != "Position" || cell(axes, c) != "X")
      continue;
    if (cell(axes, c + 1) != "Y" || cell(axes, c + 2) != "Z" || cell(types, c + 2) != type ||
        cell(names, c + 2) != cell(names, c))
      throw FormatError::AtLine(source_name, axes_line,
                                "columns X, Y, Z of " + type + " \"" + cell(names, c) + "\" from column " +
                                    std::to_string(c + 1));
    std::string name = cell(names, c);
    if (name.empty()) name = "M" + std::to_string(marker_names.size() + 1);
    if (type == "Rigid Body Marker") name += " (solved)";
    columns.push_back({c});
    marker_names.push_back(std::move(name));
    last_cell = c + 2;
    c += 2;
  }

  double to_mm = 1000.0;
  if (const auto unit = header.find("Length Units"); unit != header.end()) {
    const auto scale = UnitToMillimetres(unit->second);
    if (!scale) throw FormatError::AtLine(source_name, 1, "Length Units Meters, Centimeters or Millimeters, not \"" + unit->second + "\"");
    to_mm = *scale;
  }
  double rate = 0;
  for (const char* key : {"Export Frame Rate", "Capture Frame Rate"})
    if (const auto it = header.find(key); it != header.end()) {
      const auto value = ParseDouble(it->second);
      if (!value || !text::IsSaneRate(*value))
        throw FormatError::AtLine(source_name, 1, std::string(key) + " a rate in Hz, not \"" + it->second + "\"");
      rate = *value;
      break;
    }
  if (!(rate > 0)) throw FormatError::AtLine(source_name, 1, "an Export Frame Rate or Capture Frame Rate");

  // Rows: sized for the non-empty lines left (counted on LF only, so mixed line endings may
  // undercount: the take grows when it runs out). Each row holds at least last_cell commas, which
  // bounds the rows by the bytes left, so a header naming thousands of markers over rows of one
  // cell cannot size a huge matrix, and growing never passes that bound.
  const auto bytes_left = static_cast<std::int64_t>(text.size() - lines.pos);
  const std::int64_t max_rows = bytes_left / static_cast<std::int64_t>(last_cell) + 1;
  core::Take take(marker_names, 0, rate);
  take.ResizeFrames(std::min(text::CountNonEmptyLines(text.data() + lines.pos, text.data() + text.size()), max_rows));
  std::int64_t rows = 0, first_frame_number = 0;
  while (lines.Next(line)) {
    if (Trim(line).empty()) continue;
    const auto cells = SplitCsv(line);
    if (cells.size() <= last_cell)
      throw FormatError::AtLine(source_name, lines.number,
                                std::to_string(last_cell + 1) + " cells (the header's marker columns), found " +
                                    std::to_string(cells.size()));
    const auto frame = ParseDouble(cells[0]);
    if (!frame || *frame != std::floor(*frame) || std::abs(*frame) > 1e15)
      throw FormatError::AtLine(source_name, lines.number, "a whole frame number in the first cell, not \"" + cells[0] + "\"");
    if (rows == 0) first_frame_number = static_cast<std::int64_t>(*frame);
    if (rows == take.frame_count()) take.ResizeFrames(std::min(max_rows, 2 * rows + 16));
    for (std::size_t m = 0; m < columns.size(); ++m) {
      Eigen::Vector3f p = Eigen::Vector3f::Zero();
      bool present = true;
      for (int a = 0; a < 3; ++a) {
        const std::string& text_value = cells[columns[m].x + static_cast<std::size_t>(a)];
        if (text_value.empty()) {
          present = false;
          continue;
        }
        const auto value = ParseDouble(text_value);
        if (!value || !std::isfinite(*value))
          throw FormatError::AtLine(source_name, lines.number,
                                    "a number or an empty cell for " + marker_names[m] + " in column " +
                                        std::to_string(columns[m].x + static_cast<std::size_t>(a) + 1) + ", not \"" +
                                        text_value + "\"");
        p(a) = static_cast<float>(*value * to_mm);
      }
      if (present) {
        take.Position(rows, static_cast<int>(m)) = p;
        take.flags(rows, static_cast<int>(m)) = core::kMeasured;
      }
    }
    ++rows;
  }
  take.ResizeFrames(rows);
  take.first_frame = first_frame_number + 1;
  if (take.first_frame < 1) throw FormatError::AtLine(source_name, axes_line + 1, "frame numbers from 0 on");
  take.point_unit = "mm";
  take.metadata["units"] = header.count("Length Units") ? header["Length Units"] : "Meters (assumed)";
  for (const auto& [key, value] : header) take.metadata["motive." + key] = value;
  if (!rigid_bodies.empty()) take.metadata["motive.rigid_bodies"] = rigid_bodies;
  return take;
}

}  // namespace facecap::io
