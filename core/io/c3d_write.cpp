// C3D writer: Intel processor, float or int16 storage, laid out as the standard describes (header
// block 1, parameter section from block 2, data after it) so that ezc3d, BTK/Mokka and vendor
// software read it.
#include <algorithm>
#include <cmath>
#include <limits>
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

using c3d::StoreFloat;
using c3d::StoreU16;
constexpr std::size_t kBlock = 512;
constexpr std::size_t kMaxList = 255;  // one dimension of a parameter is a byte

// How one analog channel's samples become stored values: stored = v / scale + offset.
struct AnalogCoding {
  float scale = 1.0f;
  int offset = 0;   // written to ANALOG:OFFSET (int16)
  int shift = 0;    // subtracted from offset and raw alike, to bring an unsigned range into int16
};

// Parameters split as NAME, NAME2, NAME3 … with at most 255 entries each.
template <typename T, typename Make>
void AddSplit(std::vector<core::Parameter>& out, const std::string& name, const std::vector<T>& values, Make make) {
  for (std::size_t start = 0, part = 1; start < values.size() || part == 1; start += kMaxList, ++part) {
    const std::size_t end = std::min(values.size(), start + kMaxList);
    std::vector<T> chunk(values.begin() + static_cast<std::ptrdiff_t>(std::min(start, values.size())),
                         values.begin() + static_cast<std::ptrdiff_t>(end));
    out.push_back(make(part == 1 ? name : fmt::format("{}{}", name, part), chunk));
    if (end >= values.size()) break;
  }
}

void AddStrings(std::vector<core::Parameter>& out, const std::string& name, const std::vector<std::string>& values) {
  AddSplit(out, name, values, [](std::string n, const std::vector<std::string>& v) { return c3d::MakeStrings(std::move(n), v); });
}

std::uint8_t ResidualByte(float residual, float scale) {
  if (!(residual >= 0.0f) || !(scale > 0.0f)) return 0;
  const float steps = residual / scale;
  // lround without the library call for the usual range (an hour of markers is millions of
  // samples): for 0 <= steps < 255.5, steps + 0.5 is exact in double and its floor is lround's
  // half-away-from-zero result. Anything larger (or infinite) goes the original way.
  if (steps < 255.5f) return static_cast<std::uint8_t>(std::floor(static_cast<double>(steps) + 0.5));
  return static_cast<std::uint8_t>(std::clamp(std::lround(steps), 0L, 255L));
}

// Keeps the channel's own scale/offset when they reproduce every sample (bit-exactly for float
// storage, as whole numbers for int16 storage); otherwise float storage stores the physical value
// (scale 1, offset 0) and int16 storage spans the data's range.
AnalogCoding ChooseCoding(const core::AnalogChannel& channel, bool float_storage) {
  AnalogCoding keep;
  keep.scale = static_cast<float>(channel.scale);
  const double offset = channel.offset;
  // An unsigned offset (e.g. 32768): int16 storage shifts it and the counts into signed range; float
  // storage keeps it and the file says ANALOG:FORMAT UNSIGNED (Prepare).
  bool usable = std::isfinite(keep.scale) && keep.scale != 0.0f && offset == std::round(offset) && offset >= -32768 &&
                offset <= 65535;
  if (usable) {
    keep.offset = static_cast<int>(offset);
    keep.shift = !float_storage && keep.offset > 32767 ? 32768 : 0;
    for (float v : channel.samples) {
      if (float_storage) {
        const auto raw = static_cast<float>(v / static_cast<double>(keep.scale) + offset);
        const auto back = static_cast<float>((static_cast<double>(raw) - offset) * static_cast<double>(keep.scale));
        if (!(back == v || (std::isnan(back) && std::isnan(v)))) usable = false;
      } else {
        const double raw = v / static_cast<double>(keep.scale) + offset;
        const double whole = std::round(raw) - keep.shift;
        if (!(std::abs(raw - std::round(raw)) <= 1e-3) || whole < -32768 || whole > 32767) usable = false;
      }
      if (!usable) break;
    }
  }
  if (usable) return keep;
  AnalogCoding fallback;
  if (!float_storage) {
    float largest = 0.0f;
    for (float v : channel.samples)
      if (std::isfinite(v)) largest = std::max(largest, std::abs(v));
    fallback.scale = largest > 0.0f ? largest / 32000.0f : 1.0f;
  }
  return fallback;
}

class Writer {
 public:
  Writer(const core::Take& take, const C3dWriteOptions& options) : take_(take), options_(options) {}
  // The whole file in memory, or streamed to `file` a chunk of frames at a time (an hour of
  // synthesised markers is ~100 MB that need not exist twice).
  std::string Write();
  void WriteTo(AtomicFileWriter& file);

 private:
  void CheckTake();
  void ChoosePointScale();
  void BuildGroups(int data_start);
  std::string ParameterSection() const;
  void WriteHeader(std::uint8_t* header, int data_start) const;
  // Checks the take and builds the parameter section; returns the header block and parameters.
  std::string Prepare();
  std::size_t FrameBytes() const;
  // Encodes frames [begin, end) into `data` (frame `begin` at data[0]).
  void WriteData(std::uint8_t* data, std::int64_t begin, std::int64_t end) const;
  void WriteDataInParallel(std::uint8_t* data, std::int64_t begin, std::int64_t end) const;

  struct Group {
    std::string name, description;
    bool locked = false;
    std::vector<core::Parameter> parameters;
  };

  const core::Take& take_;
  const C3dWriteOptions& options_;
  bool float_ = true;
  std::int64_t frames_ = 0;
  int markers_ = 0;
  int per_frame_ = 0;  // analog samples per point frame
  float scale_ = 1.0f;   // |POINT:SCALE|
  bool residuals_ok_ = false, masks_ok_ = false;
  bool unsigned_analog_ = false;  // float storage with an offset above 32767: ANALOG:FORMAT UNSIGNED
  std::vector<AnalogCoding> coding_;
  std::vector<Group> groups_;
};

void Writer::CheckTake() {
  frames_ = take_.positions.rows();
  markers_ = take_.marker_count();
  if (markers_ > 65535) throw Error(fmt::format("C3D holds at most 65535 markers; the take has {}", markers_));
  if (take_.positions.cols() != 3 * markers_)
    throw Error(fmt::format("take positions have {} columns for {} markers (need 3 per marker)", take_.positions.cols(),
                            markers_));
  if (!(take_.rate_hz > 0.0) || !std::isfinite(take_.rate_hz))
    throw Error(fmt::format("C3D needs a frame rate > 0; the take has rate_hz = {}", take_.rate_hz));
  if (take_.first_frame < 1 || take_.first_frame + frames_ - 1 > 0xffffffffLL)
    throw Error(fmt::format("C3D frame numbers run from 1 to 2^32-1; the take has first_frame = {}", take_.first_frame));
  if (markers_ == 0 && take_.analog.empty() && static_cast<std::uint64_t>(frames_) > c3d::kMaxFramesWithoutData)
    throw Error(fmt::format("C3D holds at most {} frames with no markers and no analog channels (nothing in the file "
                            "would back a larger count); the take has {} frames",
                            c3d::kMaxFramesWithoutData, frames_));
  residuals_ok_ = take_.residuals.rows() == frames_ && take_.residuals.cols() == markers_;
  masks_ok_ = take_.camera_masks.rows() == frames_ && take_.camera_masks.cols() == markers_;
  if (!take_.analog.empty()) {
    const double rate = take_.analog[0].rate_hz;
    const double ratio = rate / take_.rate_hz;
    per_frame_ = static_cast<int>(std::lround(ratio));
    if (!(per_frame_ >= 1) || std::abs(ratio - per_frame_) > 1e-9 * ratio)
      throw Error(fmt::format("C3D stores a whole number of analog samples per frame, but the analog rate {} Hz is not a "
                              "multiple of the frame rate {} Hz; resample the analog channels first",
                              rate, take_.rate_hz));
    if (per_frame_ * take_.analog.size() > 65535)
      throw Error(fmt::format("C3D holds at most 65535 analog values per frame; the take has {} channels × {} samples",
                              take_.analog.size(), per_frame_));
    for (const auto& channel : take_.analog) {
      if (channel.rate_hz != rate)
        throw Error(fmt::format("C3D analog channels share one rate, but \"{}\" has {} Hz and \"{}\" {} Hz", channel.name,
                                channel.rate_hz, take_.analog[0].name, rate));
      if (static_cast<std::int64_t>(channel.samples.size()) != frames_ * per_frame_)
        throw Error(fmt::format("analog channel \"{}\" has {} samples; {} frames × {} per frame need {}", channel.name,
                                channel.samples.size(), frames_, per_frame_, frames_ * per_frame_));
    }
  }
  if (take_.events.size() > kMaxList)
    throw Error(fmt::format("C3D's EVENT group holds at most 255 events; the take has {}", take_.events.size()));
}

// Float storage: |POINT:SCALE| only scales the residual byte in W, so it is chosen to span the
// largest residual (residuals keep 1/255 of that range). int16: the option, else the largest
// coordinate maps to 32000 counts.
// A take read from C3D remembers its POINT:SCALE (metadata c3d.point_scale); it is reused when it
// fits the data, so C3D → C3D keeps residual bytes (and int16 counts) exactly. An int16 source's
// scale is also its residual step, so it serves float storage too: int16 → float keeps residuals
// exact instead of re-quantising them to 1/255 of the largest.
void Writer::ChoosePointScale() {
  float own = 0.0f;
  if (const auto it = take_.metadata.find("c3d.point_scale"); it != take_.metadata.end()) {
    float value = 0.0f;
    if (ParseFloat(it->second, value) && std::isfinite(value) && (float_ ? value != 0.0f : value > 0.0f)) own = std::abs(value);
  }
  float largest = 0.0f;
  // A take without markers may still have billions of (empty) frames: do not walk them.
  const std::int64_t frames = markers_ > 0 ? frames_ : 0;
  if (float_) {
    // The largest finite residual of a present sample; presence is asked only of a residual that
    // would raise it (millions of samples, mostly not).
    if (residuals_ok_)
      for (std::int64_t f = 0; f < frames; ++f) {
        const float* residual = take_.residuals.row(f).data();
        for (int m = 0; m < markers_; ++m)
          if (const float r = residual[m]; std::isfinite(r) && r > largest && take_.IsPresent(f, m)) largest = r;
      }
    if (own > 0.0f && largest <= 255.5f * own) scale_ = own;
    else scale_ = largest > 0.0f ? std::max(largest / 255.0f, 1e-6f) : 1.0f;
    return;
  }
  const auto& p = take_.positions;
  for (Eigen::Index i = 0; i < p.size(); ++i)
    if (const float v = p.data()[i]; std::isfinite(v)) largest = std::max(largest, std::abs(v));
  if (options_.point_scale > 0.0) scale_ = static_cast<float>(options_.point_scale);
  else if (own > 0.0f && largest / own <= 32767.0f) scale_ = own;
  else scale_ = largest > 0.0f ? largest / 32000.0f : 0.1f;
  for (std::int64_t f = 0; f < frames; ++f)
    for (int m = 0; m < markers_; ++m) {
      if (!take_.IsPresent(f, m)) continue;
      const auto point = take_.Position(f, m);
      for (int c = 0; c < 3; ++c)
        if (!(std::abs(std::round(point[c] / scale_)) <= 32767.0f))
          throw Error(fmt::format("marker \"{}\" frame {}: {} {} does not fit int16 storage at POINT:SCALE {}; use a "
                                  "larger point_scale or float storage",
                                  take_.marker_names[m], f, point[c], take_.point_unit, scale_));
    }
}

void Writer::BuildGroups(int data_start) {
  groups_.clear();
  const std::int64_t last = take_.first_frame + frames_ - 1;
  Group point{"POINT", "3-D point parameters", false, {}};
  auto& pp = point.parameters;
  pp.push_back(c3d::MakeInt16("USED", {markers_}, true));
  pp.push_back(c3d::MakeFloat("SCALE", {float_ ? -scale_ : scale_}, true));
  pp.push_back(c3d::MakeFloat("RATE", {static_cast<float>(take_.rate_hz)}, true));
  pp.push_back(c3d::MakeInt16("DATA_START", {data_start}, true));
  pp.push_back(c3d::MakeInt16("FRAMES", {static_cast<int>(std::min<std::int64_t>(frames_, 65535))}, true));
  if (frames_ > 65535) pp.push_back(c3d::MakeFloat("LONG_FRAMES", {static_cast<float>(frames_)}, true));
  AddStrings(pp, "LABELS", take_.marker_names);
  if (!take_.marker_descriptions.empty()) {
    std::vector<std::string> descriptions = take_.marker_descriptions;
    descriptions.resize(take_.marker_names.size());
    AddStrings(pp, "DESCRIPTIONS", descriptions);
  }
  pp.push_back(c3d::MakeString("UNITS", take_.point_unit));
  groups_.push_back(std::move(point));

  Group analog{"ANALOG", "Analog data parameters", false, {}};
  auto& ap = analog.parameters;
  const int channels = static_cast<int>(take_.analog.size());
  std::vector<std::string> labels, descriptions, units;
  std::vector<float> scales;
  std::vector<int> offsets;
  for (int c = 0; c < channels; ++c) {
    labels.push_back(take_.analog[c].name);
    descriptions.push_back(take_.analog[c].description);
    units.push_back(take_.analog[c].unit);
    scales.push_back(coding_[c].scale);
    offsets.push_back(coding_[c].offset - coding_[c].shift);
  }
  ap.push_back(c3d::MakeInt16("USED", {channels}, true));
  AddStrings(ap, "LABELS", labels);
  AddStrings(ap, "DESCRIPTIONS", descriptions);
  ap.push_back(c3d::MakeFloat("GEN_SCALE", {1.0f}, true));
  AddSplit(ap, "SCALE", scales, [](std::string n, const std::vector<float>& v) { return c3d::MakeFloat(std::move(n), v); });
  AddSplit(ap, "OFFSET", offsets, [](std::string n, const std::vector<int>& v) { return c3d::MakeInt16(std::move(n), v); });
  AddStrings(ap, "UNITS", units);
  ap.push_back(c3d::MakeFloat("RATE", {static_cast<float>(std::max(per_frame_, 1) * take_.rate_hz)}, true));
  ap.push_back(c3d::MakeString("FORMAT", unsigned_analog_ ? "UNSIGNED" : "SIGNED"));
  ap.push_back(c3d::MakeInt16("BITS", {16}, true));
  groups_.push_back(std::move(analog));

  Group trial{"TRIAL", "Trial parameters", false, {}};
  if (last >= 65535) {
    // 32-bit frame numbers as two 16-bit words, low word first.
    auto field = [](std::int64_t v) { return std::vector<int>{static_cast<int>(v & 0xffff), static_cast<int>(v >> 16)}; };
    trial.parameters.push_back(c3d::MakeInt16("ACTUAL_START_FIELD", field(take_.first_frame)));
    trial.parameters.push_back(c3d::MakeInt16("ACTUAL_END_FIELD", field(last)));
  }
  groups_.push_back(std::move(trial));

  Group event{"EVENT", "Event parameters", false, {}};
  if (!take_.events.empty()) {
    // EVENT:TIMES count from the capture's frame 1, Event::time_s from the take's first frame.
    const double time_base = static_cast<double>(take_.first_frame - 1) / take_.rate_hz;
    std::vector<std::string> names, contexts, event_descriptions;
    core::Parameter times = c3d::MakeFloat("TIMES", std::vector<float>(2 * take_.events.size()));
    times.dimensions = {2, static_cast<std::uint8_t>(take_.events.size())};
    for (std::size_t i = 0; i < take_.events.size(); ++i) {
      const core::Event& e = take_.events[i];
      names.push_back(e.name);
      contexts.push_back(e.context);
      event_descriptions.push_back(e.description);
      const double t = e.time_s + time_base;
      const double minutes = std::floor(t / 60.0);
      StoreFloat(&times.data[8 * i], static_cast<float>(minutes));
      StoreFloat(&times.data[8 * i + 4], static_cast<float>(t - 60.0 * minutes));
    }
    event.parameters.push_back(c3d::MakeInt16("USED", {static_cast<int>(take_.events.size())}, true));
    event.parameters.push_back(c3d::MakeStrings("CONTEXTS", contexts));
    event.parameters.push_back(c3d::MakeStrings("LABELS", names));
    event.parameters.push_back(c3d::MakeStrings("DESCRIPTIONS", event_descriptions));
    event.parameters.push_back(std::move(times));
  }
  groups_.push_back(std::move(event));

  Group manufacturer{"MANUFACTURER", "", false, {}};
  for (const auto& [key, value] : take_.metadata) {
    if (key.rfind("manufacturer.", 0) != 0 || key.size() == 13) continue;
    std::string name = c3d::Upper(key.substr(13));
    for (char& c : name)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    manufacturer.parameters.push_back(c3d::MakeString(name.substr(0, 127), value));
  }
  groups_.push_back(std::move(manufacturer));

  // What facecap did not interpret goes back as it came: the rest of the interpreted groups
  // (unless facecap wrote a parameter of that name itself), then every other group.
  for (const auto& extra : take_.extra_groups) {
    if (extra.name.empty() || extra.name.size() > 127) {
      Log().warn("C3D writer: parameter group with a name of {} characters dropped", extra.name.size());
      continue;
    }
    if (c3d::IsInterpretedGroup(extra.name)) {
      Group* target = nullptr;
      for (auto& g : groups_)
        if (g.name == extra.name) target = &g;
      for (const auto& parameter : extra.parameters) {
        const bool written = std::any_of(target->parameters.begin(), target->parameters.end(),
                                         [&](const core::Parameter& p) { return p.name == parameter.name; });
        if (!written && !c3d::IsInterpreted(extra.name, parameter)) target->parameters.push_back(parameter);
      }
      continue;
    }
    groups_.push_back(Group{extra.name, extra.description, extra.locked, extra.parameters});
  }
  std::erase_if(groups_, [](const Group& g) { return g.parameters.empty() && g.name != "POINT" && g.name != "ANALOG"; });
}

// Groups first, then parameters; each record's offset points at the next, the last one's is 0.
std::string Writer::ParameterSection() const {
  std::string out(4, '\0');
  out[0] = 0x01;
  out[1] = 0x50;
  out[3] = 84;  // Intel
  std::size_t previous_offset_at = std::string::npos;
  auto record = [&](const std::string& name, bool locked, int id, const std::string& body) {
    if (name.empty() || name.size() > 127) throw Error(fmt::format("C3D parameter name \"{}\" must have 1 to 127 characters", name));
    const std::size_t start = out.size();
    if (previous_offset_at != std::string::npos) {
      const std::size_t offset = start - previous_offset_at;
      if (offset > 32767) throw Error("a C3D parameter record is larger than 32 KiB (the offset field is 16-bit)");
      StoreU16(reinterpret_cast<std::uint8_t*>(&out[previous_offset_at]), static_cast<std::uint16_t>(offset));
    }
    const auto length = static_cast<std::int8_t>(name.size());
    out.push_back(static_cast<char>(locked ? -length : length));
    out.push_back(static_cast<char>(static_cast<std::int8_t>(id)));
    out += name;
    previous_offset_at = out.size();
    out.append(2, '\0');
    out += body;
  };
  auto description = [](const std::string& text) {
    const std::string clipped = text.substr(0, 255);
    return std::string(1, static_cast<char>(clipped.size())) + clipped;
  };
  if (groups_.size() > 127) throw Error(fmt::format("C3D holds at most 127 parameter groups; writing {}", groups_.size()));
  for (std::size_t g = 0; g < groups_.size(); ++g)
    record(groups_[g].name, groups_[g].locked, -static_cast<int>(g + 1), description(groups_[g].description));
  for (std::size_t g = 0; g < groups_.size(); ++g)
    for (const auto& p : groups_[g].parameters) {
      std::size_t elements = 1;
      for (std::uint8_t d : p.dimensions) elements *= d;
      if (p.dimensions.size() > 255 || (p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4) ||
          elements * static_cast<std::size_t>(std::abs(p.type)) != p.data.size())
        throw Error(fmt::format("C3D parameter {}:{} has type {}, {} dimensions and {} bytes, which do not agree",
                                groups_[g].name, p.name, p.type, p.dimensions.size(), p.data.size()));
      std::string body;
      body.push_back(static_cast<char>(p.type));
      body.push_back(static_cast<char>(p.dimensions.size()));
      body.append(p.dimensions.begin(), p.dimensions.end());
      body.append(p.data.begin(), p.data.end());
      body += description(p.description);
      record(p.name, p.locked, static_cast<int>(g + 1), body);
    }
  const std::size_t blocks = (out.size() + kBlock - 1) / kBlock;
  if (blocks > 255) throw Error(fmt::format("the C3D parameter section needs {} blocks; at most 255 fit", blocks));
  out.resize(blocks * kBlock, '\0');
  out[2] = static_cast<char>(blocks);
  return out;
}

void Writer::WriteHeader(std::uint8_t* h, int data_start) const {
  const std::int64_t last = take_.first_frame + frames_ - 1;
  auto word = [&](int k, std::uint16_t value) { StoreU16(h + 2 * (k - 1), value); };
  h[0] = 2;
  h[1] = 0x50;
  word(2, static_cast<std::uint16_t>(markers_));
  word(3, static_cast<std::uint16_t>(per_frame_ * take_.analog.size()));
  word(4, static_cast<std::uint16_t>(std::min<std::int64_t>(take_.first_frame, 65535)));
  word(5, static_cast<std::uint16_t>(std::clamp<std::int64_t>(last, 0, 65535)));
  StoreFloat(h + 12, float_ ? -scale_ : scale_);
  word(9, static_cast<std::uint16_t>(data_start));
  word(10, static_cast<std::uint16_t>(std::max(per_frame_, 1)));
  StoreFloat(h + 20, static_cast<float>(take_.rate_hz));
  if (take_.events.empty()) return;
  const double time_base = static_cast<double>(take_.first_frame - 1) / take_.rate_hz;
  const std::size_t count = std::min<std::size_t>(take_.events.size(), 18);
  word(150, 0x3039);
  word(151, static_cast<std::uint16_t>(count));
  for (std::size_t i = 0; i < count; ++i) {
    StoreFloat(h + 304 + 4 * i, static_cast<float>(take_.events[i].time_s + time_base));
    h[376 + i] = 0;  // displayed
    std::string label = take_.events[i].name.substr(0, 4);
    label.resize(4, ' ');
    std::memcpy(h + 396 + 4 * i, label.data(), 4);
  }
}

void Writer::WriteData(std::uint8_t* data, std::int64_t begin, std::int64_t end) const {
  const std::size_t word = float_ ? 4 : 2;
  const std::size_t channels = take_.analog.size();
  const std::size_t frame_bytes = word * (4 * static_cast<std::size_t>(markers_) + channels * per_frame_);
  if (frame_bytes == 0) return;
  // Division (not a reciprocal) exactly as ChooseCoding checked it, so a kept coding stays exact.
  std::vector<double> scale(channels), offset(channels);
  for (std::size_t c = 0; c < channels; ++c) {
    scale[c] = static_cast<double>(coding_[c].scale);
    offset[c] = coding_[c].offset;
  }
  for (std::int64_t f = begin; f < end; ++f) {
    std::uint8_t* out = data + static_cast<std::size_t>(f - begin) * frame_bytes;
    const float* position = take_.positions.row(f).data();
    for (int m = 0; m < markers_; ++m, out += 4 * word) {
      const float x = position[3 * m], y = position[3 * m + 1], z = position[3 * m + 2];
      const bool present = !std::isnan(x) && !std::isnan(y) && !std::isnan(z);
      const int packed = present ? ((masks_ok_ ? take_.camera_masks(f, m) & 0x7f : 0) << 8) |
                                       (residuals_ok_ ? ResidualByte(take_.residuals(f, m), scale_) : 0)
                                 : -1;
      if (float_) {
        const float values[4] = {present ? x : 0.0f, present ? y : 0.0f, present ? z : 0.0f, static_cast<float>(packed)};
        std::memcpy(out, values, 16);
      } else {
        // Division as in ChoosePointScale's range check, so a value that passed it cannot wrap.
        auto count = [&](float v) { return static_cast<std::uint16_t>(present ? std::lround(v / scale_) : 0); };
        StoreU16(out, count(x));
        StoreU16(out + 2, count(y));
        StoreU16(out + 4, count(z));
        StoreU16(out + 6, static_cast<std::uint16_t>(packed));
      }
    }
    for (int s = 0; s < per_frame_; ++s)
      for (std::size_t c = 0; c < channels; ++c, out += word) {
        const float v = take_.analog[c].samples[static_cast<std::size_t>(f) * per_frame_ + s];
        const double stored = v / scale[c] + offset[c] - coding_[c].shift;
        if (float_) {
          StoreFloat(out, static_cast<float>(stored));
        } else {
          const long whole = std::isfinite(stored) ? std::clamp(std::lround(stored), -32768L, 32767L) : 0L;
          StoreU16(out, static_cast<std::uint16_t>(whole));
        }
      }
  }
}

std::size_t Writer::FrameBytes() const {
  return (float_ ? 4 : 2) * (4 * static_cast<std::size_t>(markers_) + take_.analog.size() * per_frame_);
}

std::string Writer::Prepare() {
  options_.Check();
  float_ = options_.storage == C3dWriteOptions::Storage::kFloat;
  CheckTake();
  ChoosePointScale();
  for (const auto& channel : take_.analog) coding_.push_back(ChooseCoding(channel, float_));
  // One FORMAT holds for every channel's OFFSET: when one needs UNSIGNED, negative offsets cannot be
  // written, and those channels store physical values instead.
  unsigned_analog_ = float_ && std::any_of(coding_.begin(), coding_.end(), [](const AnalogCoding& c) { return c.offset > 32767; });
  if (unsigned_analog_)
    for (AnalogCoding& coding : coding_)
      if (coding.offset < 0) coding = AnalogCoding{};
  // DATA_START's value does not change the section's size, so a first pass measures it.
  BuildGroups(0);
  const int data_start = static_cast<int>(2 + ParameterSection().size() / kBlock);
  BuildGroups(data_start);
  const std::string parameters = ParameterSection();
  std::string head(kBlock + parameters.size(), '\0');
  WriteHeader(reinterpret_cast<std::uint8_t*>(head.data()), data_start);
  std::memcpy(head.data() + kBlock, parameters.data(), parameters.size());
  return head;
}

// Large ranges are encoded on all cores in contiguous frame ranges (the work cannot throw).
void Writer::WriteDataInParallel(std::uint8_t* data, std::int64_t begin, std::int64_t end) const {
  const std::size_t bytes = FrameBytes() * static_cast<std::size_t>(end - begin);
  const int threads = bytes < (std::size_t{2} << 20) ? 1 : std::clamp(core::HardwareThreads(), 1, 8);
  const std::int64_t frames = end - begin;
  const auto part = [&](int t) { return begin + frames * t / threads; };
  // On the shared pool: each chunk of an hour's file (4 MiB, ~20 of them) started a thread.
  core::ParallelFor(static_cast<std::size_t>(threads), threads, [&](std::size_t t) {
    const int i = static_cast<int>(t);
    WriteData(data + FrameBytes() * static_cast<std::size_t>(part(i) - part(0)), part(i), part(i + 1));
  });
}

std::string Writer::Write() {
  std::string out = Prepare();
  const std::size_t data_bytes = FrameBytes() * static_cast<std::size_t>(frames_);
  const std::size_t head = out.size();
  out.resize(head + (data_bytes + kBlock - 1) / kBlock * kBlock, '\0');
  WriteDataInParallel(reinterpret_cast<std::uint8_t*>(out.data()) + head, 0, frames_);
  return out;
}

void Writer::WriteTo(AtomicFileWriter& file) {
  file.Write(Prepare());
  const std::size_t frame_bytes = FrameBytes();
  const std::size_t data_bytes = frame_bytes * static_cast<std::size_t>(frames_);
  // Chunks of whole frames, encoded into one reused buffer.
  const std::int64_t chunk_frames =
      std::max<std::int64_t>(1, static_cast<std::int64_t>(options_.chunk_bytes / std::max<std::size_t>(frame_bytes, 1)));
  std::string chunk;
  for (std::int64_t first = 0; first < frames_ && frame_bytes > 0; first += chunk_frames) {
    const std::int64_t last = std::min(frames_, first + chunk_frames);
    chunk.resize(frame_bytes * static_cast<std::size_t>(last - first));
    WriteDataInParallel(reinterpret_cast<std::uint8_t*>(chunk.data()), first, last);
    file.Write(chunk);
  }
  const std::size_t padding = (data_bytes + kBlock - 1) / kBlock * kBlock - data_bytes;
  file.Write(std::string(padding, '\0'));
}

}  // namespace

std::string SerializeC3d(const core::Take& take, const C3dWriteOptions& options) {
  return Writer(take, options).Write();
}

void WriteC3d(const core::Take& take, const std::filesystem::path& path, const C3dWriteOptions& options) {
  AtomicFileWriter file(path);
  Writer(take, options).WriteTo(file);
  file.Commit();
}

}  // namespace facecap::io
