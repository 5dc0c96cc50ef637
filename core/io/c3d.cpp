// C3D pieces shared by the reader (c3d_read.cpp) and the writer (c3d_write.cpp): options, sniffing,
// and typed access to normalised parameters.
#include "core/io/c3d.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/c3d_internal.h"

namespace facecap::io {

void C3dWriteOptions::Check() const {
  if (storage != Storage::kFloat && storage != Storage::kInt16)
    throw OptionsError(fmt::format("C3dWriteOptions::storage = {} must be kFloat or kInt16", static_cast<int>(storage)));
  if (!std::isfinite(point_scale) || point_scale < 0.0)
    throw OptionsError(fmt::format("C3dWriteOptions::point_scale = {} must be >= 0 (0 = choose from the data)",
                                   point_scale));
  if (chunk_bytes < 1) throw OptionsError("C3dWriteOptions::chunk_bytes = 0 must be >= 1");
}

double C3dSampleCounts::PresentFraction() const {
  const auto markers = static_cast<std::int64_t>(present_per_marker.size());
  if (frames * markers == 0) return 0.0;
  std::int64_t present = 0;
  for (const std::int64_t count : present_per_marker) present += count;
  return static_cast<double>(present) / static_cast<double>(frames * markers);
}

bool SniffC3d(std::span<const std::uint8_t> head) {
  if (head.size() < 512 || head[1] != 0x50 || head[0] < 2) return false;
  // When the parameter section lies within the head its processor byte must be 84–86. Otherwise the
  // header block must look binary: its reserved words are zero, while a text file that happens to
  // start with "?P" (Praat's chronological TextGrid starts with "\"Praat") has no NUL at all.
  const std::size_t processor_at = (static_cast<std::size_t>(head[0]) - 1) * 512 + 3;
  if (processor_at < head.size()) return head[processor_at] >= 84 && head[processor_at] <= 86;
  return std::count(head.begin(), head.begin() + 512, std::uint8_t{0}) >= 64;
}

namespace c3d {

const char* ProcessorName(Processor processor) {
  switch (processor) {
    case Processor::kIntel: return "Intel";
    case Processor::kDec: return "DEC";
    case Processor::kMips: return "MIPS";
  }
  return "?";
}

std::string Upper(std::string_view text) {
  std::string upper(text);
  for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return upper;
}

std::string TrimRight(std::string_view text) {
  std::size_t end = text.size();
  while (end > 0 && (text[end - 1] == ' ' || text[end - 1] == '\0')) --end;
  return std::string(text.substr(0, end));
}

const core::Parameter* FindParameter(const std::vector<core::ParameterGroup>& groups, std::string_view group,
                                     std::string_view name) {
  for (const auto& g : groups) {
    if (g.name != group) continue;
    for (const auto& p : g.parameters)
      if (p.name == name) return &p;
  }
  return nullptr;
}

std::vector<double> Numbers(const core::Parameter& parameter) {
  std::vector<double> values;
  const std::vector<std::uint8_t>& data = parameter.data;
  switch (parameter.type) {
    case 1:
      values.assign(data.begin(), data.end());
      break;
    case 2:
      values.reserve(data.size() / 2);
      for (std::size_t i = 0; i + 2 <= data.size(); i += 2)
        values.push_back(LoadI16(&data[i], Processor::kIntel));
      break;
    case 4:
      values.reserve(data.size() / 4);
      for (std::size_t i = 0; i + 4 <= data.size(); i += 4) values.push_back(LoadIntelFloat(&data[i]));
      break;
    default:
      break;
  }
  return values;
}

std::optional<double> FirstNumber(const core::Parameter* parameter) {
  if (parameter == nullptr) return std::nullopt;
  const std::vector<double> values = Numbers(*parameter);
  if (values.empty()) return std::nullopt;
  return values.front();
}

std::optional<std::uint32_t> FirstUnsigned(const core::Parameter* parameter) {
  if (parameter == nullptr || parameter->data.empty()) return std::nullopt;
  if (parameter->type == 2 && parameter->data.size() >= 2) return LoadU16(parameter->data.data(), Processor::kIntel);
  if (parameter->type == 1) return parameter->data[0];
  if (parameter->type == 4) {
    const double value = LoadIntelFloat(parameter->data.data());
    if (!(value >= 0.0) || value > 4294967295.0) return std::nullopt;
    return static_cast<std::uint32_t>(std::lround(value));
  }
  return std::nullopt;
}

std::vector<std::string> Strings(const core::Parameter& parameter) {
  std::vector<std::string> strings;
  if (parameter.type != -1) return strings;
  const std::string_view data(reinterpret_cast<const char*>(parameter.data.data()), parameter.data.size());
  if (parameter.dimensions.size() <= 1) {
    strings.push_back(TrimRight(data));
    return strings;
  }
  const std::size_t length = parameter.dimensions[0];
  if (length == 0) {
    // Empty strings take no bytes, so the other dimensions (up to 254 of up to 255) are not bounded
    // by the file: saturate at the most entries any 16-bit count can index.
    std::uint64_t count = 1;
    for (std::size_t d = 1; d < parameter.dimensions.size(); ++d)
      count = std::min<std::uint64_t>(count * parameter.dimensions[d], kMaxCount);
    strings.assign(count, std::string());
    return strings;
  }
  for (std::size_t at = 0; at + length <= data.size(); at += length) strings.push_back(TrimRight(data.substr(at, length)));
  return strings;
}

bool IsContinuation(std::string_view name, std::string_view base) {
  if (name.substr(0, base.size()) != base) return false;
  const std::string_view rest = name.substr(base.size());
  if (rest.empty()) return true;
  for (char c : rest)
    if (c < '0' || c > '9') return false;
  return rest != "1" && rest[0] != '0';
}

std::vector<std::string> StringsContinued(const std::vector<core::ParameterGroup>& groups, std::string_view group,
                                          std::string_view name) {
  std::vector<std::string> all;
  const core::Parameter* first = FindParameter(groups, group, name);
  if (first == nullptr) return all;
  all = Strings(*first);
  // Entries past kMaxCount cannot be indexed by any count; stopping there bounds the copies.
  for (int part = 2; all.size() < kMaxCount; ++part) {
    const core::Parameter* next = FindParameter(groups, group, fmt::format("{}{}", name, part));
    if (next == nullptr) break;
    const std::vector<std::string> more = Strings(*next);
    all.insert(all.end(), more.begin(), more.begin() + static_cast<std::ptrdiff_t>(std::min(more.size(), kMaxCount - all.size())));
  }
  return all;
}

std::vector<double> NumbersContinued(const std::vector<core::ParameterGroup>& groups, std::string_view group,
                                     std::string_view name) {
  std::vector<double> all;
  const core::Parameter* first = FindParameter(groups, group, name);
  if (first == nullptr) return all;
  all = Numbers(*first);
  for (int part = 2;; ++part) {
    const core::Parameter* next = FindParameter(groups, group, fmt::format("{}{}", name, part));
    if (next == nullptr) break;
    const std::vector<double> more = Numbers(*next);
    all.insert(all.end(), more.begin(), more.end());
  }
  return all;
}

bool IsInterpretedGroup(std::string_view group) {
  return group == "POINT" || group == "ANALOG" || group == "TRIAL" || group == "EVENT" || group == "MANUFACTURER";
}

bool IsInterpreted(std::string_view group, const core::Parameter& parameter) {
  const std::string_view name = parameter.name;
  if (group == "POINT")
    return name == "USED" || name == "SCALE" || name == "RATE" || name == "DATA_START" || name == "FRAMES" ||
           name == "LONG_FRAMES" || name == "UNITS" || IsContinuation(name, "LABELS") ||
           IsContinuation(name, "DESCRIPTIONS");
  if (group == "ANALOG")
    return name == "USED" || name == "GEN_SCALE" || name == "RATE" || name == "FORMAT" || name == "BITS" ||
           IsContinuation(name, "LABELS") || IsContinuation(name, "DESCRIPTIONS") || IsContinuation(name, "SCALE") ||
           IsContinuation(name, "OFFSET") || IsContinuation(name, "UNITS");
  if (group == "TRIAL") return name == "ACTUAL_START_FIELD" || name == "ACTUAL_END_FIELD";
  // ICON_IDS and GENERIC_FLAGS are not interpreted: they are carried through unchanged.
  if (group == "EVENT")
    return name == "USED" || name == "CONTEXTS" || name == "LABELS" || name == "DESCRIPTIONS" || name == "TIMES";
  // Text fields become metadata "manufacturer.<name>"; numeric ones (VERSION) are carried.
  if (group == "MANUFACTURER") return parameter.type == -1;
  return false;
}

void KeepUninterpretedGroups(const std::vector<core::ParameterGroup>& groups, core::Take& take) {
  for (const auto& group : groups) {
    if (!IsInterpretedGroup(group.name)) {
      take.extra_groups.push_back(group);
      continue;
    }
    core::ParameterGroup rest;
    rest.name = group.name;
    rest.description = group.description;
    rest.locked = group.locked;
    for (const auto& parameter : group.parameters) {
      if (!IsInterpreted(group.name, parameter)) {
        rest.parameters.push_back(parameter);
      } else if (group.name == "MANUFACTURER") {
        std::string text;
        for (const auto& s : Strings(parameter)) text += (text.empty() ? "" : "\n") + s;
        std::string key = parameter.name;  // metadata keys are lower case: manufacturer.company
        for (char& c : key) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        take.metadata["manufacturer." + key] = text;
      }
    }
    if (!rest.parameters.empty()) take.extra_groups.push_back(std::move(rest));
  }
}

core::Parameter MakeInt16(std::string name, const std::vector<int>& values, bool scalar) {
  core::Parameter parameter;
  parameter.name = std::move(name);
  parameter.type = 2;
  if (!scalar) parameter.dimensions.push_back(static_cast<std::uint8_t>(values.size()));
  parameter.data.resize(2 * values.size());
  for (std::size_t i = 0; i < values.size(); ++i)
    StoreU16(&parameter.data[2 * i], static_cast<std::uint16_t>(values[i] & 0xffff));
  return parameter;
}

core::Parameter MakeFloat(std::string name, const std::vector<float>& values, bool scalar) {
  core::Parameter parameter;
  parameter.name = std::move(name);
  parameter.type = 4;
  if (!scalar) parameter.dimensions.push_back(static_cast<std::uint8_t>(values.size()));
  parameter.data.resize(4 * values.size());
  for (std::size_t i = 0; i < values.size(); ++i) StoreFloat(&parameter.data[4 * i], values[i]);
  return parameter;
}

core::Parameter MakeString(std::string name, std::string_view value) {
  core::Parameter parameter;
  parameter.name = std::move(name);
  parameter.type = -1;
  const std::string_view clipped = value.substr(0, 255);
  parameter.dimensions.push_back(static_cast<std::uint8_t>(clipped.size()));
  parameter.data.assign(clipped.begin(), clipped.end());
  return parameter;
}

core::Parameter MakeStrings(std::string name, const std::vector<std::string>& values) {
  core::Parameter parameter;
  parameter.name = std::move(name);
  parameter.type = -1;
  std::size_t length = 1;  // never 0: some readers divide by the string length
  for (const auto& value : values) length = std::max(length, std::min<std::size_t>(value.size(), 255));
  parameter.dimensions = {static_cast<std::uint8_t>(length), static_cast<std::uint8_t>(values.size())};
  parameter.data.assign(length * values.size(), ' ');
  for (std::size_t i = 0; i < values.size(); ++i)
    std::memcpy(&parameter.data[i * length], values[i].data(), std::min(length, values[i].size()));
  return parameter;
}

}  // namespace c3d
}  // namespace facecap::io
