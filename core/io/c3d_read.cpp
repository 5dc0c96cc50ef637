// C3D reader. Every offset and count is checked against the input before it is used, and nothing
// is allocated from a header field until the data it describes is known to be in the file, so the
// memory used stays a small multiple of the input size whatever the header claims.
#include <algorithm>
#include <cmath>
#include <limits>
#ifdef __linux__
#include <sys/mman.h>
#endif
#include <vector>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/c3d.h"
#include "core/io/c3d_internal.h"
#include "core/io/file_util.h"
#include "core/log.h"
#include "core/parallel.h"

namespace facecap::io {
namespace {

using c3d::Processor;
constexpr std::uint64_t kBlock = 512;
constexpr std::uint16_t kEventKey = 0x3039;  // 12345: the header holds 4-character events
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Each worker pre-faults the part of the big arrays it is about to write, in one system call:
// in a VM, taking a page fault per 4 KiB costs about as much as the decoding. (Transparent huge
// pages were tried and rejected: compaction made the first parse of a process 5× slower.)
void Prefault(void* data, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_POPULATE_WRITE)
  constexpr std::uintptr_t kPage = 4096;
  const auto begin = (reinterpret_cast<std::uintptr_t>(data) + kPage - 1) & ~(kPage - 1);
  const auto end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(kPage - 1);
  if (end > begin + 16 * kPage) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_POPULATE_WRITE);
#else
  (void)data;
  (void)bytes;
#endif
}

struct FrameLayout {
  std::uint64_t points, channels, per_frame, frame_bytes, word;
  float coordinate_scale, residual_scale;
  bool analog_identity;  // every channel has scale 1 and offset 0: stored value = sample
  const double* factor;
  const double* offset;
  float* const* analog_out;
};

// Decodes frames [begin, end). `load_point` gives a point's 4 words as floats (int16 values are
// exact in float), `load_analog` one analog word; both are inlined per storage and processor, so
// the inner loops carry no dispatch.
template <typename LoadPoint, typename LoadAnalog>
void DecodeFrames(const std::uint8_t* data, const FrameLayout& l, std::uint64_t begin, std::uint64_t end,
                  core::Take& take, LoadPoint load_point, LoadAnalog load_analog) {
  const std::uint64_t markers = l.points;
  Prefault(take.positions.data() + begin * 3 * markers, (end - begin) * 3 * markers * sizeof(float));
  Prefault(take.residuals.data() + begin * markers, (end - begin) * markers * sizeof(float));
  Prefault(take.camera_masks.data() + begin * markers, (end - begin) * markers);
  Prefault(take.flags.data() + begin * markers, (end - begin) * markers);
  for (std::uint64_t f = begin; f < end; ++f) {
    const std::uint8_t* src = data + f * l.frame_bytes;
    float* position = take.positions.data() + f * 3 * markers;
    float* residual = take.residuals.data() + f * markers;
    std::uint8_t* mask = take.camera_masks.data() + f * markers;
    std::uint8_t* flag = take.flags.data() + f * markers;
    for (std::uint64_t m = 0; m < markers; ++m) {
      float v[4];
      load_point(src + 4 * l.word * m, v);
      const float w = v[3];
      const float x = v[0] * l.coordinate_scale, y = v[1] * l.coordinate_scale, z = v[2] * l.coordinate_scale;
      // Only W < 0 marks a missing sample (the standard); (0,0,0) with W >= 0 is a real position.
      if (!(w >= 0.0f) || std::isnan(x + y + z)) [[unlikely]] {
        position[3 * m] = position[3 * m + 1] = position[3 * m + 2] = kNaN;
        residual[m] = -1.0f;
        mask[m] = 0;
        flag[m] = 0;
        continue;
      }
      // In float files W is a float whose integer value carries the int16 packing.
      const auto packed = static_cast<std::uint32_t>(std::min(w, 65535.0f));
      position[3 * m] = x;
      position[3 * m + 1] = y;
      position[3 * m + 2] = z;
      residual[m] = static_cast<float>(packed & 0xff) * l.residual_scale;
      mask[m] = static_cast<std::uint8_t>((packed >> 8) & 0x7f);
      flag[m] = core::kMeasured;
    }
    const std::uint8_t* analog = src + 4 * l.word * markers;
    for (std::uint64_t s = 0; s < l.per_frame; ++s) {
      const std::uint64_t sample = f * l.per_frame + s;
      for (std::uint64_t c = 0; c < l.channels; ++c) {
        const float raw = load_analog(analog + l.word * (s * l.channels + c));
        l.analog_out[c][sample] =
            l.analog_identity ? raw : static_cast<float>((static_cast<double>(raw) - l.offset[c]) * l.factor[c]);
      }
    }
  }
}

// Names from a corrupt file can hold any byte; messages show them as ASCII.
std::string Printable(std::string_view text) {
  std::string shown(text.substr(0, 40));
  for (char& c : shown)
    if (c < 0x20 || c > 0x7e) c = '?';
  return shown;
}

class Reader {
 public:
  Reader(std::span<const std::uint8_t> bytes, const std::string& source) : bytes_(bytes), source_(source) {}
  core::Take Read();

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

  void ReadParameters(std::uint64_t start);
  void NormaliseData(core::Parameter& parameter, const std::uint8_t* data) const;
  std::uint64_t DataStart() const;
  void FrameRange(core::Take& take, std::uint64_t& frames) const;
  void ReadPoints(core::Take& take);
  void ReadEvents(core::Take& take) const;
  void KeepGroups(core::Take& take) const;

  std::span<const std::uint8_t> bytes_;
  const std::string& source_;
  Processor processor_ = Processor::kIntel;
  std::uint64_t parameter_start_ = 0;
  std::vector<core::ParameterGroup> groups_;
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
void Reader::ReadParameters(std::uint64_t start) {
  const std::uint64_t size = bytes_.size();
  struct Pending {
    int group_id;
    core::Parameter parameter;
  };
  std::vector<Pending> pending;
  std::vector<int> group_ids;
  // Records may run past the declared block count (BTK's parameterOverflow, Dance), but not into
  // the data: a chain pointing there ends the section (sample02's SGI files end with a garbage
  // offset of 16129).
  const std::uint64_t data_block = Word(9);
  const std::uint64_t chain_end = data_block > bytes_[0] ? std::min(size, (data_block - 1) * kBlock) : size;
  std::uint64_t at = start + 4;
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
    std::uint64_t body = offset_at + 2;
    auto need = [&](std::uint64_t bytes, const char* what) {
      if (body + bytes > size) Fail(body, fmt::format("{} of parameter record \"{}\" within the file", what, shown));
    };
    if (id < 0) {
      need(1, "the description length");
      const std::uint64_t description_length = bytes_[body];
      need(1 + description_length, "the description");
      core::ParameterGroup group;
      group.name = std::move(name);
      group.locked = name_length < 0;
      group.description.assign(reinterpret_cast<const char*>(&bytes_[body + 1]), description_length);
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
      need(data_size + 1, "the data");
      parameter.data.resize(data_size);
      NormaliseData(parameter, &bytes_[body]);
      body += data_size;
      const std::uint64_t description_length = bytes_[body];
      need(1 + description_length, "the description");
      parameter.description.assign(reinterpret_cast<const char*>(&bytes_[body + 1]), description_length);
      pending.push_back({id, std::move(parameter)});
    }
    if (offset == 0) break;
    at = offset_at + static_cast<std::uint64_t>(offset);
  }
  for (auto& [group_id, parameter] : pending) {
    const auto known = std::find(group_ids.begin(), group_ids.end(), group_id);
    if (known == group_ids.end()) {
      Log().warn("{}: parameter {} belongs to undefined group {}; dropped", source_, parameter.name, group_id);
      continue;
    }
    groups_[known - group_ids.begin()].parameters.push_back(std::move(parameter));
  }
}

// POINT:DATA_START wins over header word 9 when it is usable: sample08's TEST files show both
// agreeing, and writers that get one wrong mostly leave the parameter at 0.
std::uint64_t Reader::DataStart() const {
  const std::uint64_t size = bytes_.size();
  auto usable = [&](std::uint64_t block) {
    return block >= 2 && block * kBlock - kBlock <= size && (block - 1) * kBlock > parameter_start_;
  };
  if (const auto parameter = c3d::FirstUnsigned(Find("POINT", "DATA_START")); parameter && usable(*parameter))
    return (*parameter - 1) * kBlock;
  const std::uint64_t header = Word(9);
  if (usable(header)) return (header - 1) * kBlock;
  Fail(16, fmt::format("a data start block (header word 9 = {}, POINT:DATA_START) after the parameter section and "
                       "within the file",
                       header));
}

// Header words 4/5 are 16-bit; beyond 65535 frames the header saturates and TRIAL's 32-bit
// ACTUAL_START/END_FIELD (low word first) or POINT:LONG_FRAMES/FRAMES carry the real range.
void Reader::FrameRange(core::Take& take, std::uint64_t& frames) const {
  std::uint64_t first = Word(4);
  const std::uint64_t last = Word(5);
  frames = last >= first ? last - first + 1 : 0;
  if (last == 65535 || last < first) {
    const core::Parameter* start = Find("TRIAL", "ACTUAL_START_FIELD");
    const core::Parameter* end = Find("TRIAL", "ACTUAL_END_FIELD");
    auto field = [](const core::Parameter* p) -> std::optional<std::uint64_t> {
      if (p == nullptr || p->type != 2 || p->data.size() < 4) return std::nullopt;
      return c3d::LoadU16(&p->data[0], Processor::kIntel) |
             (static_cast<std::uint64_t>(c3d::LoadU16(&p->data[2], Processor::kIntel)) << 16);
    };
    const auto s = field(start), e = field(end);
    const auto long_frames = c3d::FirstNumber(Find("POINT", "LONG_FRAMES"));
    if (s && e && *s >= 1 && *e >= *s) {
      first = *s;
      frames = *e - *s + 1;
    } else if (long_frames && *long_frames >= 1 && *long_frames < 4294967296.0) {
      frames = static_cast<std::uint64_t>(*long_frames);
    } else if (const auto point_frames = c3d::FirstUnsigned(Find("POINT", "FRAMES")); point_frames) {
      frames = *point_frames;
    }
  }
  take.first_frame = static_cast<std::int64_t>(std::max<std::uint64_t>(first, 1));
}

void Reader::ReadPoints(core::Take& take) {
  const std::uint64_t size = bytes_.size();
  const auto used = c3d::FirstUnsigned(Find("POINT", "USED"));
  const std::uint64_t points = used ? *used : Word(2);
  const auto scale_parameter = c3d::FirstNumber(Find("POINT", "SCALE"));
  const float scale = static_cast<float>(scale_parameter ? *scale_parameter : HeaderFloat(7));
  const bool float_storage = scale < 0.0f;
  const float residual_scale = std::abs(scale);
  const auto rate_parameter = c3d::FirstNumber(Find("POINT", "RATE"));
  take.rate_hz = rate_parameter && *rate_parameter > 0 ? *rate_parameter : HeaderFloat(11);
  if (!std::isfinite(take.rate_hz) || take.rate_hz < 0) take.rate_hz = 0.0;

  // Analog layout: header word 3 (values per frame) divided by ANALOG:USED is the layout the data
  // really has; ANALOG:RATE / POINT:RATE and header word 10 are fallbacks.
  const auto analog_used = c3d::FirstUnsigned(Find("ANALOG", "USED"));
  const std::uint64_t w3 = Word(3), w10 = Word(10);
  const std::uint64_t channels = analog_used ? *analog_used : (w10 > 0 ? w3 / w10 : 0);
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

  std::uint64_t frames = 0;
  FrameRange(take, frames);
  const std::uint64_t data_start = DataStart();
  const std::uint64_t word = float_storage ? 4 : 2;
  const std::uint64_t analog_values = channels * per_frame;
  const std::uint64_t frame_bytes = word * (4 * points + analog_values);
  const std::uint64_t available = size - std::min(size, data_start);
  if (frame_bytes > 0 && frames > available / frame_bytes) {
    const std::uint64_t complete = available / frame_bytes;
    Fail(data_start + complete * frame_bytes,
         fmt::format("frame {} of {} ({} bytes each from byte {}: {} points, {} analog values), but the file ends at "
                     "byte {}; the file is truncated or its frame count is wrong",
                     complete + 1, frames, frame_bytes, data_start, points, analog_values, size));
  }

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
  const bool unsigned_analog =
      !float_storage && format != nullptr && !c3d::Strings(*format).empty() && c3d::Strings(*format)[0] == "UNSIGNED";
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
    channel.samples.resize(frames * per_frame);
  }

  // With frame_bytes == 0 there is nothing to decode; otherwise frames > 0 proves that a frame is
  // no larger than the file. Every element is written below, so the matrices skip the NaN fill.
  const auto rows = static_cast<Eigen::Index>(frames);  // 0 columns when there are no markers: no memory
  if (frame_bytes == 0) frames = 0;
  take.positions.resize(rows, 3 * static_cast<Eigen::Index>(points));
  take.residuals.resize(rows, static_cast<Eigen::Index>(points));
  take.camera_masks.resize(rows, static_cast<Eigen::Index>(points));
  take.flags.resize(rows, static_cast<Eigen::Index>(points));
  std::vector<float*> analog_out(channels);
  bool identity = true;
  for (std::uint64_t c = 0; c < channels; ++c) {
    analog_out[c] = take.analog[c].samples.data();
    identity &= factor[c] == 1.0 && offset[c] == 0.0;
  }
  const FrameLayout layout{points, channels, per_frame, frame_bytes, word, float_storage ? 1.0f : scale,
                           residual_scale, identity, factor.data(), offset.data(), analog_out.data()};
  const std::uint8_t* data = bytes_.data() + data_start;
  const Processor processor = processor_;
  auto decode = [&](std::uint64_t begin, std::uint64_t end) {
    if (float_storage && processor == Processor::kIntel) {
      DecodeFrames(data, layout, begin, end, take, [](const std::uint8_t* p, float* v) { std::memcpy(v, p, 16); },
                   [](const std::uint8_t* p) { return c3d::LoadIntelFloat(p); });
    } else if (float_storage) {
      DecodeFrames(
          data, layout, begin, end, take,
          [processor](const std::uint8_t* p, float* v) {
            for (int i = 0; i < 4; ++i) v[i] = c3d::LoadFloat(p + 4 * i, processor);
          },
          [processor](const std::uint8_t* p) { return c3d::LoadFloat(p, processor); });
    } else {
      DecodeFrames(
          data, layout, begin, end, take,
          [processor](const std::uint8_t* p, float* v) {
            for (int i = 0; i < 4; ++i) v[i] = c3d::LoadI16(p + 2 * i, processor);
          },
          [processor, unsigned_analog](const std::uint8_t* p) {
            return unsigned_analog ? static_cast<float>(c3d::LoadU16(p, processor))
                                   : static_cast<float>(c3d::LoadI16(p, processor));
          });
    }
  };
  // Large files decode on all cores in contiguous frame ranges (the work cannot throw).
  const std::uint64_t threads =
      frames * frame_bytes < (std::uint64_t{64} << 20) ? 1 : std::clamp<std::uint64_t>(static_cast<std::uint64_t>(core::HardwareThreads()), 1, 8);
  core::ParallelFor(threads, static_cast<int>(threads),
              [&](std::size_t t) { decode(frames * t / threads, frames * (t + 1) / threads); });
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

void Reader::KeepGroups(core::Take& take) const {
  for (const auto& group : groups_) {
    if (!c3d::IsInterpretedGroup(group.name)) {
      take.extra_groups.push_back(group);
      continue;
    }
    core::ParameterGroup rest;
    rest.name = group.name;
    rest.description = group.description;
    rest.locked = group.locked;
    for (const auto& parameter : group.parameters) {
      if (!c3d::IsInterpreted(group.name, parameter)) {
        rest.parameters.push_back(parameter);
      } else if (group.name == "MANUFACTURER") {
        std::string text;
        for (const auto& s : c3d::Strings(parameter)) text += (text.empty() ? "" : "\n") + s;
        std::string key = parameter.name;  // metadata keys are lower case: manufacturer.company
        for (char& c : key) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        take.metadata["manufacturer." + key] = text;
      }
    }
    if (!rest.parameters.empty()) take.extra_groups.push_back(std::move(rest));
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
  KeepGroups(take);
  return take;
}

}  // namespace

core::Take ParseC3d(std::span<const std::uint8_t> bytes, const std::string& source_name) {
  return Reader(bytes, source_name).Read();
}

core::Take ReadC3d(const std::filesystem::path& path) {
  const std::string bytes = ReadFileBytes(path);
  return ParseC3d(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), path.string());
}

}  // namespace facecap::io
