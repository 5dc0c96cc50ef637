#include "viewer/take_trim.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <optional>

#include <fmt/format.h>

#include "core/error.h"
#include "prep/sync_detect.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

namespace {

// A take with a timecode but no rate for it (recorders that do not know it) counts at 30 fps,
// QTM's default.
int TimecodeFps(const core::TakeInfo& info) { return info.timecode_fps.value_or(30); }

// Timecode frames the take's start moves by, when the take has a timecode; nullopt when not.
// Throws when the shift is not a whole number of timecode frames (the timecode would lie).
std::optional<std::int64_t> TimecodeShift(const core::TakeInfo& info, std::int64_t first, double rate_hz) {
  if (!info.timecode) return std::nullopt;
  const int fps = TimecodeFps(info);
  const double frames = static_cast<double>(first) / rate_hz * fps;
  const double whole = std::round(frames);
  if (std::abs(frames - whole) > 1e-6) {
    // The smallest first frame that moves the timecode by whole frames: rate / gcd(rate, fps).
    const auto rate = static_cast<std::int64_t>(std::llround(rate_hz));
    const std::int64_t step = rate > 0 && std::abs(rate_hz - rate) < 1e-9 ? rate / std::gcd(rate, std::int64_t{fps}) : 0;
    throw Error(fmt::format("the take's timecode ({} fps) cannot start at frame {} ({:.3f} timecode frames in): choose a "
                            "first frame that is a multiple of {} so it stays exact",
                            fps, first, frames, step > 0 ? std::to_string(step) : "a whole timecode frame"));
  }
  return static_cast<std::int64_t>(whole);
}

std::string FormatTimecode(std::int64_t frames, int fps) {
  return fmt::format("{:02}:{:02}:{:02}:{:02}", frames / (3600LL * fps) % 24, frames / (60LL * fps) % 60, frames / fps % 60,
                     frames % fps);
}

// Keeps the 0-based rows of [first, end) in a list of rows, shifted by -first.
std::vector<std::int64_t> TrimRowList(const std::vector<std::int64_t>& rows, TrimRange range) {
  std::vector<std::int64_t> kept;
  for (const std::int64_t row : rows)
    if (row >= range.first && row < range.end) kept.push_back(row - range.first);
  return kept;
}

}  // namespace

TrimRange ComposeTrims(const std::vector<TrimRange>& trims) {
  TrimRange total{0, -1};
  for (const TrimRange& trim : trims) {
    if (total.end < 0) {
      total = trim;
      continue;
    }
    total = {total.first + trim.first, total.first + trim.end};
  }
  return total;
}

void CheckTrim(const TakeData& take, std::int64_t first, std::int64_t end) {
  if (end <= first) throw Error(fmt::format("frames {}–{} are an empty range: the last frame must not be before the first", first, end - 1));
  if (first < 0 || end > take.frames())
    throw Error(fmt::format("frames {}–{} are outside take {} (frames 0–{})", first, end - 1, take.id, take.frames() - 1));
  if (first == 0 && end == take.frames()) throw Error(fmt::format("frames 0–{} are the whole take: nothing to trim", end - 1));
  if (take.synthetic) throw Error("this take is not part of a session: export it instead of trimming it");
  if (fs::exists(take.dir / "audio.wav") || take.info.LastEntry(core::Stage::kSync, "offset_s"))
    throw Error("prep has already cut this take's audio and fitted its sync from the current first frame (takes/" + take.id +
                "/audio.wav, a \"sync fit\" history entry): trimming now would put them out of step; trim before prep");
  TimecodeShift(take.info, first, take.rate_hz());
}

core::Take TrimRows(const core::Take& take, std::int64_t first, std::int64_t end) {
  core::Take out = take;
  const std::int64_t frames = end - first;
  out.positions = take.positions.middleRows(first, frames);
  if (take.residuals.rows() == take.frame_count()) out.residuals = take.residuals.middleRows(first, frames);
  if (take.camera_masks.rows() == take.frame_count()) out.camera_masks = take.camera_masks.middleRows(first, frames);
  if (take.flags.rows() == take.frame_count()) out.flags = take.flags.middleRows(first, frames);
  out.first_frame = take.first_frame + first;
  const double shift_s = take.rate_hz > 0 ? first / take.rate_hz : 0.0;
  const double duration_s = take.rate_hz > 0 ? frames / take.rate_hz : 0.0;
  for (core::AnalogChannel& channel : out.analog) {
    // Analog samples of frame k are [k, k + 1) · rate_hz / marker rate (C3D stores whole frames).
    const double per_frame = take.rate_hz > 0 ? channel.rate_hz / take.rate_hz : 0.0;
    const auto begin = std::min(channel.samples.size(), static_cast<std::size_t>(std::llround(first * per_frame)));
    const auto stop = std::min(channel.samples.size(), static_cast<std::size_t>(std::llround(end * per_frame)));
    channel.samples = std::vector<float>(channel.samples.begin() + begin, channel.samples.begin() + std::max(begin, stop));
  }
  out.events.clear();
  for (core::Event event : take.events) {
    event.time_s -= shift_s;
    if (event.time_s >= 0 && event.time_s <= duration_s) out.events.push_back(std::move(event));
  }
  return out;
}

TakeData TrimTakeData(const TakeData& take, std::int64_t first, std::int64_t end) {
  TakeData out = take;
  out.lab = TrimRows(take.lab, first, end);
  if (take.head) out.head = TrimRows(*take.head, first, end);
  if (take.head_pose.rows() == take.frames()) out.head_pose = take.head_pose.middleRows(first, end - first);
  if (take.unlabelled) out.unlabelled = TrimRows(*take.unlabelled, first, end);
  return out;
}

namespace {

constexpr const char* kTimingKeys[] = {"frames", "first_frame", "capture_start_s", "timecode", "dropped_frames", "gaps"};
constexpr const char* kRecordingTimingKeys[] = {"tracker_first_frame", "dropped_frame_count", "events", "audio_offset_estimate_s"};

}  // namespace

nlohmann::json TimingOf(const core::TakeInfo& info) {
  const auto json = nlohmann::json::parse(info.ToJson().dump());
  nlohmann::json timing = nlohmann::json::object();
  for (const char* key : kTimingKeys) timing[key] = json.contains(key) ? json[key] : nlohmann::json();
  if (info.recording)
    for (const char* key : kRecordingTimingKeys) timing[key] = json.contains(key) ? json[key] : nlohmann::json();
  return timing;
}

core::TakeInfo WithTiming(const core::TakeInfo& info, const nlohmann::json& timing) {
  auto json = nlohmann::json::parse(info.ToJson().dump());
  for (const auto& [key, value] : timing.items()) {
    if (value.is_null()) json.erase(key);
    else json[key] = value;
  }
  return core::TakeInfo::FromJson(json, "take.json (timing restored)");
}

core::TakeInfo TrimTakeInfo(const core::TakeInfo& take_info, TrimRange range, std::int64_t frames_before,
                            double rate_hz) {
  core::TakeInfo info = take_info;
  const nlohmann::json before = TimingOf(take_info);
  const double shift_s = range.first / rate_hz;
  const double duration_s = range.frames() / rate_hz;
  info.frames = range.frames();
  info.first_frame += range.first;
  if (info.capture_start_s) *info.capture_start_s += shift_s;
  if (const auto frames = TimecodeShift(info, range.first, rate_hz)) {
    const int fps = TimecodeFps(info);
    const std::int64_t start = prep::TimecodeToFrames(*info.timecode, fps);
    if (start < 0) throw Error("take.json \"timecode\" \"" + *info.timecode + "\" is not HH:MM:SS:FF");
    info.timecode = FormatTimecode(start + *frames, fps);
  }
  info.dropped_frames = TrimRowList(info.dropped_frames, range);
  std::vector<core::TakeGap> gaps;
  for (core::TakeGap gap : info.gaps) {
    const std::int64_t gap_first = std::max(gap.first_frame, range.first);
    const std::int64_t gap_end = std::min(gap.first_frame + gap.frames, range.end);
    if (gap_end <= gap_first) continue;
    gap.first_frame = gap_first - range.first;
    gap.frames = gap_end - gap_first;
    gaps.push_back(std::move(gap));
  }
  info.gaps = std::move(gaps);
  std::int64_t events_dropped = 0;
  if (info.recording) {
    core::RecordingInfo& recording = *info.recording;
    recording.tracker_first_frame += range.first;
    recording.dropped_frame_count = static_cast<std::int64_t>(info.dropped_frames.size());
    std::vector<core::TakeEvent> events;
    for (core::TakeEvent event : recording.events) {
      event.time_s -= shift_s;
      if (event.time_s < 0 || event.time_s > duration_s) {
        ++events_dropped;
        continue;
      }
      events.push_back(std::move(event));
    }
    recording.events = std::move(events);
    // The take's audio recording is not cut: its estimated frame 0 moves with the take's.
    if (recording.audio_offset_estimate_s) *recording.audio_offset_estimate_s += shift_s;
  }
  info.AddHistory(core::Stage::kStudioTrim, {{"kept_first", range.first},
                                             {"kept_last", range.end - 1},
                                             {"frames_before", frames_before},
                                             {"frames_after", range.frames()},
                                             {"time_shift_s", shift_s},
                                             {"events_dropped", events_dropped},
                                             {"before", before}});
  return info;
}

core::Annotation ShiftAnnotation(const core::Annotation& annotation, double shift_s, double duration_s) {
  core::Annotation out;
  out.start_s = 0.0;
  out.end_s = duration_s;
  for (const core::LabelTier& tier : annotation.tiers) {
    core::LabelTier cut = tier;
    cut.start_s = 0.0;
    cut.end_s = duration_s;
    cut.intervals.clear();
    cut.points.clear();
    for (core::Interval interval : tier.intervals) {
      interval.start_s = std::max(interval.start_s - shift_s, 0.0);
      interval.end_s = std::min(interval.end_s - shift_s, duration_s);
      if (interval.end_s > interval.start_s) cut.intervals.push_back(std::move(interval));
    }
    for (core::PointLabel point : tier.points) {
      point.time_s -= shift_s;
      if (point.time_s >= 0 && point.time_s <= duration_s) cut.points.push_back(std::move(point));
    }
    out.tiers.push_back(std::move(cut));
  }
  return out;
}

double TrimmedSeconds(const core::TakeInfo& info) {
  double seconds = 0.0;
  for (const core::HistoryEntry& entry : info.history) {
    if (entry.stage == core::Stage::kStudioRevert) seconds = 0.0;  // the trims before it were undone
    if (entry.stage == core::Stage::kStudioTrim) seconds += entry.details.value("time_shift_s", 0.0);
  }
  return seconds;
}

}  // namespace facecap::viewer
