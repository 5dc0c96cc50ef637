// C3D reader. Every offset and count is checked against the input before it is used, and nothing
// is allocated from a header field until the data it describes is known to be in the file, so the
// memory used stays a small multiple of the input size whatever the header claims.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <vector>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/c3d.h"
#include "core/io/c3d_decode.h"
#include "core/io/c3d_frame_count.h"
#include "core/io/c3d_internal.h"
#include "core/io/file_util.h"
#include "core/io/mapped_file.h"
#include "core/log.h"
#include "core/memory.h"

namespace facecap::io {
namespace {

using c3d::FrameLayout;
using c3d::Processor;
constexpr std::uint64_t kBlock = 512;
constexpr std::uint16_t kEventKey = 0x3039;  // 12345: the header holds 4-character events

// Names from a corrupt file can hold any byte; messages show them as ASCII.
std::string Printable(std::string_view text) {
  std::string shown(text.substr(0, 40));
  for (char& c : shown)
    if (c < 0x20 || c > 0x7e) c = '?';
  return shown;
}

class Reader {
 public:
  // `file`, when given, holds `bytes`: decoding then reads ahead and gives back what it has read.
  // `count_only`: the take gets no samples (0 rows, analog channels without samples); the present
  // samples are counted instead (present_per_marker, frames).
  Reader(std::span<const std::uint8_t> bytes, const std::string& source, const MappedFile* file, bool count_only = false)
      : bytes_(bytes), source_(source), file_(file), count_only_(count_only) {}
  core::Take Read();
  std::vector<std::string> TakeRepairs() { return std::move(repairs_); }
  std::vector<std::string> TakeWarnings() { return std::move(warnings_); }
  bool truncated() const { return truncated_; }
  std::int64_t frames() const { return frames_; }
  std::vector<std::int64_t> TakePresent() { return std::move(present_); }

 private:
  [[noreturn]] void Fail(std::uint64_t offset, const std::string& expected) const {
    throw FormatError::AtByte(source_, offset, expected);
  }
  // Header word `k` (1-based, as the standard numbers them).
  std::uint16_t Word(int k) const { return c3d::LoadU16(&bytes_[2 * (k - 1)], processor_); }
  float HeaderFloat(int k) const { return c3d::LoadFloat(&bytes_[2 * (k - 1)], processor_); }
  const core::Parameter* Find(std::string_view group, std::string_view name) const {
    return c3d::FindParameter(groups_, group, name);
  }

  // Byte offset of a parameter's data in the file (for messages), or 0.
  std::uint64_t DataAt(std::string_view group, std::string_view name) const {
    const auto found = data_at_.find(fmt::format("{}:{}", group, name));
    return found != data_at_.end() ? found->second : 0;
  }
  std::uint64_t Count(std::string_view group, std::string_view name, std::uint64_t fallback) const;

  void ReadParameters(std::uint64_t start);
  void NormaliseData(core::Parameter& parameter, const std::uint8_t* data) const;
  std::uint64_t DataStart();
  c3d::FrameEvidence GatherFrameEvidence(std::uint64_t frame_bytes, std::uint64_t data_start) const;
  void ReadPoints(core::Take& take);
  void ReadEvents(core::Take& take) const;

  std::span<const std::uint8_t> bytes_;
  const std::string& source_;
  const MappedFile* file_;
  bool count_only_ = false;
  std::int64_t frames_ = 0;                // rows of the take (as read, or as counted)
  std::vector<std::int64_t> present_;     // count_only: present samples per marker
  Processor processor_ = Processor::kIntel;
  std::uint64_t parameter_start_ = 0;
  std::vector<core::ParameterGroup> groups_;
  std::map<std::string, std::uint64_t> data_at_;  // "GROUP:NAME" → byte of its data
  std::vector<std::string> repairs_;              // what a damaged file needed, one sentence each
  std::vector<std::string> warnings_;             // frame counts that disagree, a truncated file
  bool truncated_ = false;
};

void Reader::NormaliseData(core::Parameter& parameter, const std::uint8_t* data) const {
  const std::size_t size = parameter.data.size();
  if (size == 0) return;  // memcpy from/to a null pointer is undefined even for 0 bytes
  std::memcpy(parameter.data.data(), data, size);
  if (processor_ == Processor::kIntel) return;
  if (parameter.type == 2) {
    for (std::size_t i = 0; i + 2 <= size; i += 2) c3d::StoreU16(&parameter.data[i], c3d::LoadU16(data + i, processor_));
  } else if (parameter.type == 4) {
    for (std::size_t i = 0; i + 4 <= size; i += 4) c3d::StoreFloat(&parameter.data[i], c3d::LoadFloat(data + i, processor_));
  }
}

// Records are chained by their offset-to-next; the chain must move forward, which bounds the loop
// by the file size. The section's declared block count is not trusted (real files get it wrong).
// Where a record and its offset disagree, the offset wins (it is what every reader follows) and
// the repair is noted.
void Reader::ReadParameters(std::uint64_t start) {
  const std::uint64_t size = bytes_.size();
  struct Pending {
    int group_id;
    core::Parameter parameter;
    std::uint64_t data_at;
  };
  std::vector<Pending> pending;
  std::vector<int> group_ids;
  // Records may run past the declared block count (BTK's parameterOverflow, Dance), but not into
  // the data: a chain pointing there ends the section (sample02's SGI files end with a garbage
  // offset of 16129).
  const std::uint64_t data_block = Word(9);
  const std::uint64_t chain_end = data_block > bytes_[0] ? std::min(size, (data_block - 1) * kBlock) : size;
  const std::uint64_t declared_blocks = bytes_[start + 2];
  const std::uint64_t declared_end = start + declared_blocks * kBlock;
  std::uint64_t records_end = 0;  // end of the last record read
  std::vector<std::pair<int, std::string>> cut_descriptions;  // (group id, parameter) or (0, group)
  struct Overlap {
    int group_id;
    std::string name;
    std::uint64_t at, data_size, next;
  };
  std::vector<Overlap> overlapping;  // parameters dropped because their data run into the next record
  std::uint64_t at = start + 4;
  std::string last_name;
  while (at + 2 <= chain_end) {
    const auto name_length = static_cast<std::int8_t>(bytes_[at]);
    const auto id = static_cast<std::int8_t>(bytes_[at + 1]);
    if (name_length == 0 || id == 0) break;  // end marker used by several writers
    const std::uint64_t length = static_cast<std::uint64_t>(std::abs(name_length));
    const std::uint64_t offset_at = at + 2 + length;
    if (offset_at + 2 > size) Fail(at, "a parameter record (name and offset to the next record) within the file");
    std::string name = c3d::Upper(std::string_view(reinterpret_cast<const char*>(&bytes_[at + 2]), length));
    const std::string shown = Printable(name);
    const std::int16_t offset = c3d::LoadI16(&bytes_[offset_at], processor_);
    if (offset < 0) Fail(offset_at, fmt::format("a non-negative offset to the next parameter record after \"{}\"", shown));
    // Where the next record starts; a record must not reach into it.
    const std::uint64_t next = offset == 0 ? size : offset_at + static_cast<std::uint64_t>(offset);
    std::uint64_t body = offset_at + 2;
    auto need = [&](std::uint64_t bytes, const char* what) {
      if (body + bytes > size) Fail(body, fmt::format("{} of parameter record \"{}\" within the file", what, shown));
    };
    // The description: a length byte and the text, cut where the next record starts (writers that
    // leave the length byte out count their offset without it). True when it was cut.
    auto description = [&](std::string& text) {
      if (offset != 0 && next <= body) {  // not even the length byte before the next record
        text.clear();
        return true;
      }
      need(1, "the description length");
      std::uint64_t description_length = bytes_[body];
      const bool cut = offset != 0 && body + 1 + description_length > next;
      if (cut) description_length = next - body - 1;
      need(1 + description_length, "the description");
      text.assign(reinterpret_cast<const char*>(&bytes_[body + 1]), description_length);
      body += 1 + description_length;
      return cut;
    };
    if (id < 0) {
      core::ParameterGroup group;
      group.name = std::move(name);
      group.locked = name_length < 0;
      if (description(group.description)) cut_descriptions.emplace_back(0, group.name);
      const auto known = std::find(group_ids.begin(), group_ids.end(), -id);
      if (known != group_ids.end()) {
        core::ParameterGroup& existing = groups_[known - group_ids.begin()];
        existing.name = group.name;
        existing.description = group.description;
      } else {
        group_ids.push_back(-id);
        groups_.push_back(std::move(group));
      }
    } else {
      need(2, "the type and dimension count");
      core::Parameter parameter;
      parameter.name = std::move(name);
      parameter.locked = name_length < 0;
      parameter.type = static_cast<std::int8_t>(bytes_[body]);
      if (parameter.type != -1 && parameter.type != 1 && parameter.type != 2 && parameter.type != 4)
        Fail(body, fmt::format("parameter type -1, 1, 2 or 4 for \"{}\" (found {})", shown, parameter.type));
      const std::uint64_t dimension_count = bytes_[body + 1];
      body += 2;
      need(dimension_count, "the dimensions");
      parameter.dimensions.assign(&bytes_[body], &bytes_[body] + dimension_count);
      body += dimension_count;
      // Up to 255 dimensions of up to 255: saturate the product just above the file size.
      std::uint64_t elements = 1;
      for (std::uint8_t d : parameter.dimensions) elements = std::min(elements * d, size + 1);
      const std::uint64_t data_size = elements * static_cast<std::uint64_t>(std::abs(parameter.type));
      if (elements > size) Fail(body, fmt::format("the data of parameter \"{}\" within the file", shown));
      if (offset != 0 && next <= size && body + data_size > next) {
        // Its dimensions promise bytes that belong to the next record: the values are not its own.
        overlapping.push_back({id, shown, at, data_size, next});
      } else {
        need(data_size, "the data");
        parameter.data.resize(data_size);
        NormaliseData(parameter, &bytes_[body]);
        const std::uint64_t data_at = body;
        body += data_size;
        if (description(parameter.description)) cut_descriptions.emplace_back(id, parameter.name);
        pending.push_back({id, std::move(parameter), data_at});
      }
    }
    records_end = std::max(records_end, std::min(body, next));
    last_name = shown;
    if (offset == 0) break;
    at = next;
  }
  if (at > chain_end)
    repairs_.push_back(fmt::format("the offset after parameter record \"{}\" points to byte {}, past the {} at byte {}; "
                                   "the parameter section was ended there",
                                   last_name, at, chain_end < size ? "data start" : "end of the file", chain_end));
  if (declared_blocks > 0 && records_end > declared_end)
    repairs_.push_back(fmt::format("parameter records continue past the {} block{} the section declares (byte {}) up to "
                                   "byte {}; they were read",
                                   declared_blocks, declared_blocks == 1 ? "" : "s", declared_end, records_end));
  auto group_name = [&](int group_id) -> std::string {
    const auto known = std::find(group_ids.begin(), group_ids.end(), group_id);
    return known == group_ids.end() ? std::to_string(group_id) : groups_[known - group_ids.begin()].name;
  };
  for (const Overlap& o : overlapping)
    repairs_.push_back(fmt::format("parameter {}:{} at byte {} declares {} bytes of data, but the next record starts at "
                                   "byte {}; the parameter was dropped",
                                   group_name(o.group_id), o.name, o.at, o.data_size, o.next));
  if (!cut_descriptions.empty()) {
    std::string names;
    for (std::size_t i = 0; i < cut_descriptions.size() && i < 4; ++i) {
      const auto& [group_id, name] = cut_descriptions[i];
      names += fmt::format("{}{}{}", i > 0 ? ", " : "", group_id == 0 ? "" : group_name(group_id) + ":", Printable(name));
    }
    if (cut_descriptions.size() > 4) names += ", …";
    const bool one = cut_descriptions.size() == 1;
    repairs_.push_back(fmt::format("{} parameter record{} ({}) reach{} past the offset to the next record; the "
                                   "description{} cut there",
                                   cut_descriptions.size(), one ? "" : "s", names, one ? "es" : "",
                                   one ? " was" : "s were"));
  }
  for (auto& [group_id, parameter, data_at] : pending) {
    const auto known = std::find(group_ids.begin(), group_ids.end(), group_id);
    if (known == group_ids.end()) {
      repairs_.push_back(fmt::format("parameter {} belongs to undefined group {}; it was dropped",
                                     Printable(parameter.name), group_id));
      continue;
    }
    core::ParameterGroup& group = groups_[known - group_ids.begin()];
    data_at_.emplace(group.name + ":" + parameter.name, data_at);
    group.parameters.push_back(std::move(parameter));
  }
}

// POINT:DATA_START wins over header word 9 when it is usable: sample08's TEST files show both
// agreeing, and writers that get one wrong mostly leave the parameter at 0.
std::uint64_t Reader::DataStart() {
  const std::uint64_t size = bytes_.size();
  auto usable = [&](std::uint64_t block) {
    return block >= 2 && block * kBlock - kBlock <= size && (block - 1) * kBlock > parameter_start_;
  };
  const std::uint64_t header = Word(9);
  const auto parameter = c3d::FirstUnsigned(Find("POINT", "DATA_START"));
  if (parameter && usable(*parameter)) {
    if (*parameter != header)
      repairs_.push_back(fmt::format("header word 9 (data start block {}) and POINT:DATA_START (block {}) disagree; "
                                     "POINT:DATA_START was used",
                                     header, *parameter));
    return (*parameter - 1) * kBlock;
  }
  if (usable(header)) {
    if (parameter)
      repairs_.push_back(fmt::format("POINT:DATA_START = {} is not a usable data start block; header word 9 (block {}) "
                                     "was used",
                                     *parameter, header));
    return (header - 1) * kBlock;
  }
  Fail(16, fmt::format("a data start block (header word 9 = {}, POINT:DATA_START) after the parameter section and "
                       "within the file",
                       header));
}

// POINT:USED and ANALOG:USED: 16-bit counts, which some writers store as floats. A float that is not
// a whole number from 0 to 65535 is refused rather than believed (2e7 "points" of a 1 KB file).
std::uint64_t Reader::Count(std::string_view group, std::string_view name, std::uint64_t fallback) const {
  const core::Parameter* parameter = Find(group, name);
  if (parameter != nullptr && parameter->type == 4 && parameter->data.size() >= 4) {
    const float value = c3d::LoadIntelFloat(parameter->data.data());
    if (!(value >= 0.0f && value <= static_cast<float>(c3d::kMaxCount) && value == std::floor(value)))
      Fail(DataAt(group, name), fmt::format("{}:{} (stored as a float) to be a whole number from 0 to {}, as C3D "
                                            "counts are 16-bit; found {}",
                                            group, name, c3d::kMaxCount, value));
    return static_cast<std::uint64_t>(value);
  }
  const auto used = c3d::FirstUnsigned(parameter);
  return used ? *used : fallback;
}

// Everything the file says about its frame count (see c3d_frame_count.h). TRIAL's fields are 32-bit
// numbers as two 16-bit words, low word first.
c3d::FrameEvidence Reader::GatherFrameEvidence(std::uint64_t frame_bytes, std::uint64_t data_start) const {
  c3d::FrameEvidence e;
  e.header_first = Word(4);
  e.header_last = Word(5);
  auto field = [](const core::Parameter* p) -> std::optional<std::uint64_t> {
    if (p == nullptr || p->type != 2 || p->data.size() < 4) return std::nullopt;
    return c3d::LoadU16(&p->data[0], Processor::kIntel) |
           (static_cast<std::uint64_t>(c3d::LoadU16(&p->data[2], Processor::kIntel)) << 16);
  };
  e.trial_start = field(Find("TRIAL", "ACTUAL_START_FIELD"));
  e.trial_end = field(Find("TRIAL", "ACTUAL_END_FIELD"));
  e.trial_at = DataAt("TRIAL", "ACTUAL_END_FIELD");
  if (const auto long_frames = c3d::FirstNumber(Find("POINT", "LONG_FRAMES"));
      long_frames && *long_frames >= 1 && *long_frames < 4294967296.0)
    e.long_frames = static_cast<std::uint64_t>(*long_frames);
  e.long_frames_at = DataAt("POINT", "LONG_FRAMES");
  if (const auto point_frames = c3d::FirstUnsigned(Find("POINT", "FRAMES")); point_frames) e.point_frames = *point_frames;
  e.point_frames_at = DataAt("POINT", "FRAMES");
  const std::uint64_t size = bytes_.size();
  e.frame_bytes = frame_bytes;
  e.data_start = data_start;
  e.file_size = size;
  if (frame_bytes > 0) {
    e.whole_frames = (size - std::min(size, data_start)) / frame_bytes;
    // Trailing all-zero frames inside the last 512-byte block: a block's padding (at most 512
    // bytes are looked at).
    const std::uint64_t last_block = size - std::min<std::uint64_t>(size, kBlock);
    while (e.padding_frames < e.whole_frames) {
      const std::uint64_t at = data_start + (e.whole_frames - e.padding_frames - 1) * frame_bytes;
      if (at < last_block || std::any_of(&bytes_[at], &bytes_[at] + frame_bytes, [](std::uint8_t b) { return b != 0; })) break;
      ++e.padding_frames;
    }
  }
  return e;
}

void Reader::ReadPoints(core::Take& take) {
  const std::uint64_t points = Count("POINT", "USED", Word(2));
  const auto scale_parameter = c3d::FirstNumber(Find("POINT", "SCALE"));
  const float scale = static_cast<float>(scale_parameter ? *scale_parameter : HeaderFloat(7));
  const bool float_storage = scale < 0.0f;
  const float residual_scale = std::abs(scale);
  const auto rate_parameter = c3d::FirstNumber(Find("POINT", "RATE"));
  take.rate_hz = rate_parameter && *rate_parameter > 0 ? *rate_parameter : HeaderFloat(11);
  if (!std::isfinite(take.rate_hz) || take.rate_hz < 0) take.rate_hz = 0.0;

  // Analog layout: header word 3 (values per frame) divided by ANALOG:USED is the layout the data
  // really has; ANALOG:RATE / POINT:RATE and header word 10 are fallbacks.
  const std::uint64_t w3 = Word(3), w10 = Word(10);
  const std::uint64_t channels = Count("ANALOG", "USED", w10 > 0 ? w3 / w10 : 0);
  std::uint64_t per_frame = 0;
  if (channels > 0) {
    const auto analog_rate = c3d::FirstNumber(Find("ANALOG", "RATE"));
    if (w3 > 0 && w3 % channels == 0) {
      per_frame = w3 / channels;
    } else if (analog_rate && take.rate_hz > 0 && std::abs(*analog_rate / take.rate_hz - std::round(*analog_rate / take.rate_hz)) < 1e-6 &&
               *analog_rate / take.rate_hz < 65536) {
      per_frame = static_cast<std::uint64_t>(std::round(*analog_rate / take.rate_hz));
    } else {
      per_frame = w10;
    }
  }

  const std::uint64_t data_start = DataStart();
  const std::uint64_t word = float_storage ? 4 : 2;
  const std::uint64_t analog_values = channels * per_frame;
  const std::uint64_t frame_bytes = word * (4 * points + analog_values);
  // Never more frames than the file holds whole (see c3d_frame_count.h).
  c3d::FrameDecision declared = c3d::DecideFrameCount(GatherFrameEvidence(frame_bytes, data_start));
  std::uint64_t frames = declared.count;
  take.first_frame = static_cast<std::int64_t>(declared.first_frame);
  truncated_ = declared.truncated;
  for (std::string& warning : declared.warnings) warnings_.push_back(std::move(warning));
  // Frames declared and not one complete: nothing to read, so the counts are more likely wrong than
  // the file cut short (POINT:USED = 65000 in a file of 4 KB).
  if (declared.truncated && frames == 0)
    Fail(data_start, fmt::format("at least one complete frame of {} bytes ({} points, {} analog values) from byte {}, "
                                 "but the file ends at byte {}; the file is truncated or its counts are wrong ({})",
                                 frame_bytes, points, analog_values, data_start, bytes_.size(), warnings_.back()));
  if (frame_bytes == 0 && frames > c3d::kMaxFramesWithoutData)
    Fail(declared.at, fmt::format("at most {} frames when a frame holds no data (no points, no analog values); {} give "
                                  "{} frames, which nothing in the file backs",
                                  c3d::kMaxFramesWithoutData, declared.source, frames));

  // Names and per-channel settings (bounded by the parameter data already in memory).
  const std::vector<std::string> labels = c3d::StringsContinued(groups_, "POINT", "LABELS");
  std::vector<std::string> names(points);
  for (std::uint64_t m = 0; m < points; ++m)
    names[m] = m < labels.size() && !labels[m].empty() ? labels[m] : fmt::format("M{}", m + 1);
  take.marker_names = std::move(names);
  if (Find("POINT", "DESCRIPTIONS") != nullptr) {
    take.marker_descriptions = c3d::StringsContinued(groups_, "POINT", "DESCRIPTIONS");
    take.marker_descriptions.resize(points);
  }
  if (const core::Parameter* units = Find("POINT", "UNITS"); units != nullptr) {
    const auto strings = c3d::Strings(*units);
    if (!strings.empty() && !strings[0].empty()) take.point_unit = strings[0];
  }

  const core::Parameter* format = Find("ANALOG", "FORMAT");
  // UNSIGNED makes OFFSET unsigned whatever the storage (c3d.org); in int16 files the stored values
  // are unsigned as well, in float files they are floats either way.
  const bool unsigned_analog =
      format != nullptr && !c3d::Strings(*format).empty() && c3d::Upper(c3d::Strings(*format)[0]) == "UNSIGNED";
  const auto gen_scale = c3d::FirstNumber(Find("ANALOG", "GEN_SCALE"));
  const std::vector<double> scales = c3d::NumbersContinued(groups_, "ANALOG", "SCALE");
  const std::vector<double> offsets = c3d::NumbersContinued(groups_, "ANALOG", "OFFSET");
  const std::vector<std::string> analog_labels = c3d::StringsContinued(groups_, "ANALOG", "LABELS");
  const std::vector<std::string> analog_descriptions = c3d::StringsContinued(groups_, "ANALOG", "DESCRIPTIONS");
  const std::vector<std::string> analog_units = c3d::StringsContinued(groups_, "ANALOG", "UNITS");
  std::vector<double> factor(channels), offset(channels);
  take.analog.resize(channels);
  for (std::uint64_t c = 0; c < channels; ++c) {
    core::AnalogChannel& channel = take.analog[c];
    channel.name = c < analog_labels.size() && !analog_labels[c].empty() ? analog_labels[c] : fmt::format("Analog {}", c + 1);
    if (c < analog_descriptions.size()) channel.description = analog_descriptions[c];
    if (c < analog_units.size()) channel.unit = analog_units[c];
    channel.rate_hz = static_cast<double>(per_frame) * take.rate_hz;
    factor[c] = (gen_scale ? *gen_scale : 1.0) * (c < scales.size() ? scales[c] : 1.0);
    // An UNSIGNED file's int16 OFFSET parameter holds unsigned values (e.g. 32768 stored as −32768).
    offset[c] = c < offsets.size() ? offsets[c] : 0.0;
    if (unsigned_analog && offset[c] < 0) offset[c] += 65536.0;
    channel.scale = factor[c];
    channel.offset = offset[c];
    // The vector zero-fills what the decoder then overwrites; mapping its pages in one call first
    // saves a page fault per 4 KiB (a sixth of reading a gigabyte take with analog).
    if (count_only_) continue;
    channel.samples.reserve(frames * per_frame);
    c3d::Prefault(channel.samples.data(), frames * per_frame * sizeof(float));
    channel.samples.resize(frames * per_frame);
  }

  // With frame_bytes == 0 there is nothing to decode; otherwise frames > 0 proves that a frame is
  // no larger than the file. Every element is written below, so the matrices skip the NaN fill.
  const auto rows = static_cast<Eigen::Index>(frames);  // 0 columns when there are no markers: no memory
  frames_ = rows;
  if (frame_bytes == 0) frames = 0;
  const c3d::Storage storage{float_storage, unsigned_analog, processor_};
  const auto kept_rows = count_only_ ? Eigen::Index{0} : rows;
  take.positions.resize(kept_rows, 3 * static_cast<Eigen::Index>(points));
  take.residuals.resize(kept_rows, static_cast<Eigen::Index>(points));
  take.camera_masks.resize(kept_rows, static_cast<Eigen::Index>(points));
  take.flags.resize(kept_rows, static_cast<Eigen::Index>(points));
  // Huge pages for the two big matrices before their first touch: in this VM a fresh 4 KiB page
  // costs a hypervisor exit, and first touch, not decoding, bounds the read (bench_c3d).
  core::AdviseHugePagesFor(take.positions);
  core::AdviseHugePagesFor(take.residuals);
  std::vector<float*> analog_out(channels);
  bool identity = true;
  for (std::uint64_t c = 0; c < channels; ++c) {
    analog_out[c] = take.analog[c].samples.data();
    identity &= factor[c] == 1.0 && offset[c] == 0.0;
  }
  const FrameLayout layout{points, channels, per_frame, frame_bytes, word, float_storage ? 1.0f : scale,
                           residual_scale, identity, factor.data(), offset.data(), analog_out.data()};
  if (count_only_)
    present_ = c3d::CountPresentSamples(bytes_.data(), data_start, layout, frames, storage, file_);
  else
    c3d::DecodeAllFrames(bytes_.data(), data_start, layout, frames, storage, file_, take);
  take.metadata["c3d.processor"] = c3d::ProcessorName(processor_);
  take.metadata["c3d.storage"] = float_storage ? "float" : "int16";
  take.metadata["c3d.point_scale"] = FormatFloat(scale);
  if (channels > 0) take.metadata["c3d.analog_format"] = unsigned_analog ? "UNSIGNED" : "SIGNED";
}

// EVENT:TIMES are [minutes, seconds] from the capture's frame 1; Take::Event::time_s counts from the
// take's first frame, so (first_frame − 1) / rate is subtracted. The EVENT group is preferred;
// the header's 18-slot table is the fallback.
void Reader::ReadEvents(core::Take& take) const {
  const double time_base = take.rate_hz > 0 ? static_cast<double>(take.first_frame - 1) / take.rate_hz : 0.0;
  if (const core::Parameter* times_parameter = Find("EVENT", "TIMES"); times_parameter != nullptr) {
    const std::vector<double> times = c3d::Numbers(*times_parameter);
    std::size_t count = times.size() / 2;
    if (const auto used = c3d::FirstUnsigned(Find("EVENT", "USED")); used) count = std::min<std::size_t>(count, *used);
    const auto strings = [&](const char* name) {
      const core::Parameter* p = Find("EVENT", name);
      return p != nullptr ? c3d::Strings(*p) : std::vector<std::string>();
    };
    const auto labels = strings("LABELS"), contexts = strings("CONTEXTS"), descriptions = strings("DESCRIPTIONS");
    for (std::size_t i = 0; i < count; ++i) {
      core::Event event;
      event.name = i < labels.size() ? labels[i] : "";
      event.context = i < contexts.size() ? contexts[i] : "";
      event.description = i < descriptions.size() ? descriptions[i] : "";
      event.time_s = times[2 * i] * 60.0 + times[2 * i + 1] - time_base;
      take.events.push_back(std::move(event));
    }
    return;
  }
  if (Word(150) != kEventKey) return;
  const int count = std::min<int>(Word(151), 18);
  for (int i = 0; i < count; ++i) {
    core::Event event;
    event.time_s = static_cast<double>(c3d::LoadFloat(&bytes_[304 + 4 * i], processor_)) - time_base;
    event.name = c3d::TrimRight(std::string_view(reinterpret_cast<const char*>(&bytes_[396 + 4 * i]), 4));
    take.events.push_back(std::move(event));
  }
}

core::Take Reader::Read() {
  const std::uint64_t size = bytes_.size();
  if (size < kBlock) Fail(size, fmt::format("a 512-byte C3D header (the file has {} bytes)", size));
  if (bytes_[1] != 0x50) Fail(1, fmt::format("the C3D key 0x50 in header byte 1 (found 0x{:02x})", bytes_[1]));
  const std::uint64_t parameter_block = bytes_[0];
  parameter_start_ = (parameter_block - 1) * kBlock;
  if (parameter_block < 2 || parameter_start_ + 4 > size)
    Fail(0, fmt::format("a parameter-section block number >= 2 inside the file (found {})", parameter_block));
  const std::uint8_t processor = bytes_[parameter_start_ + 3];
  if (processor < 84 || processor > 86)
    Fail(parameter_start_ + 3, fmt::format("processor type 84 (Intel), 85 (DEC) or 86 (MIPS) (found {})", processor));
  processor_ = static_cast<Processor>(processor);
  ReadParameters(parameter_start_);
  core::Take take;
  ReadPoints(take);
  ReadEvents(take);
  c3d::KeepUninterpretedGroups(groups_, take);
  return take;
}

}  // namespace

namespace {

C3dReadResult Finish(Reader& reader, core::Take take) {
  C3dReadResult result;
  result.take = std::move(take);
  result.repairs = reader.TakeRepairs();
  result.warnings = reader.TakeWarnings();
  result.truncated = reader.truncated();
  return result;
}

C3dReadResult Parse(std::span<const std::uint8_t> bytes, const std::string& source_name, const MappedFile* file) {
  Reader reader(bytes, source_name, file);
  core::Take take = reader.Read();
  return Finish(reader, std::move(take));
}

}  // namespace

void LogC3dRepairs(const std::string& source_name, const C3dReadResult& result) {
  for (const std::string& repair : result.repairs) Log().warn("{}: damaged C3D repaired on reading: {}", source_name, repair);
  for (const std::string& warning : result.warnings) Log().warn("{}: C3D: {}", source_name, warning);
}

C3dReadResult ParseC3dWithRepairs(std::span<const std::uint8_t> bytes, const std::string& source_name) {
  return Parse(bytes, source_name, nullptr);
}

// Straight from the file's pages (MappedFile), not from a copy of the file.
C3dReadResult ReadC3dWithRepairs(const std::filesystem::path& path) {
  const MappedFile file(path);
  return Parse(file.bytes(), path.string(), &file);
}

namespace {

C3dSummary Summarise(std::span<const std::uint8_t> bytes, const std::string& source_name, const MappedFile* file) {
  Reader reader(bytes, source_name, file, /*count_only=*/true);
  core::Take take = reader.Read();
  C3dSummary summary;
  summary.samples.frames = reader.frames();
  summary.samples.present_per_marker = reader.TakePresent();
  summary.read = Finish(reader, std::move(take));
  return summary;
}

}  // namespace

C3dSummary SummariseC3d(const std::filesystem::path& path) {
  const MappedFile file(path);
  return Summarise(file.bytes(), path.string(), &file);
}

C3dSummary SummariseC3d(std::span<const std::uint8_t> bytes, const std::string& source_name) {
  return Summarise(bytes, source_name, nullptr);
}

core::Take ParseC3d(std::span<const std::uint8_t> bytes, const std::string& source_name) {
  C3dReadResult result = ParseC3dWithRepairs(bytes, source_name);
  LogC3dRepairs(source_name, result);
  return std::move(result.take);
}

core::Take ReadC3d(const std::filesystem::path& path) {
  C3dReadResult result = ReadC3dWithRepairs(path);
  LogC3dRepairs(path.string(), result);
  return std::move(result.take);
}

}  // namespace facecap::io
