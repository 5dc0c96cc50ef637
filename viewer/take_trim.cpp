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

constexpr const char* kTrimStage = "studio trim";

bool HasSyncFit(const nlohmann::json& take_json) {
  const auto it = take_json.find("history");
  if (it == take_json.end() || !it->is_array()) return false;
  return std::any_of(it->begin(), it->end(),
                     [](const nlohmann::json& entry) { return entry.is_object() && entry.value("stage", "") == "sync fit"; });
}

// Timecode frames the take's start moves by, when the take has a timecode; nullopt when not.
// Throws when the shift is not a whole number of timecode frames (the timecode would lie).
std::optional<std::int64_t> TimecodeShift(const nlohmann::json& take_json, std::int64_t first, double rate_hz) {
  const auto it = take_json.find("timecode");
  if (it == take_json.end() || !it->is_string()) return std::nullopt;
  const int fps = take_json.value("timecode_fps", 0) > 0 ? take_json.value("timecode_fps", 0) : 30;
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
nlohmann::json TrimRowList(const nlohmann::json& rows, TrimRange range) {
  nlohmann::json kept = nlohmann::json::array();
  for (const auto& row : rows)
    if (row.is_number_integer() && row.get<std::int64_t>() >= range.first && row.get<std::int64_t>() < range.end)
      kept.push_back(row.get<std::int64_t>() - range.first);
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
  if (fs::exists(take.dir / "audio.wav") || HasSyncFit(take.take_json))
    throw Error("prep has already cut this take's audio and fitted its sync from the current first frame (takes/" + take.id +
                "/audio.wav, a \"sync fit\" history entry): trimming now would put them out of step; trim before prep");
  TimecodeShift(take.take_json, first, take.rate_hz());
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

nlohmann::json TrimTakeJson(const nlohmann::json& take_json, TrimRange range, std::int64_t frames_before, double rate_hz) {
  nlohmann::json json = take_json;
  const double shift_s = range.first / rate_hz;
  const double duration_s = range.frames() / rate_hz;
  json["frames"] = range.frames();
  if (json.contains("first_frame") && json["first_frame"].is_number_integer())
    json["first_frame"] = json["first_frame"].get<std::int64_t>() + range.first;
  if (json.contains("tracker_first_frame") && json["tracker_first_frame"].is_number_integer())
    json["tracker_first_frame"] = json["tracker_first_frame"].get<std::int64_t>() + range.first;
  if (json.contains("capture_start_s") && json["capture_start_s"].is_number())
    json["capture_start_s"] = json["capture_start_s"].get<double>() + shift_s;
  if (const auto frames = TimecodeShift(json, range.first, rate_hz)) {
    const int fps = json.value("timecode_fps", 0) > 0 ? json.value("timecode_fps", 0) : 30;
    const std::int64_t start = prep::TimecodeToFrames(json["timecode"].get<std::string>(), fps);
    if (start < 0) throw Error("take.json \"timecode\" " + json["timecode"].dump() + " is not HH:MM:SS:FF");
    json["timecode"] = FormatTimecode(start + *frames, fps);
  }
  if (json.contains("dropped_frames") && json["dropped_frames"].is_array()) {
    json["dropped_frames"] = TrimRowList(json["dropped_frames"], range);
    if (json.contains("dropped_frame_count")) json["dropped_frame_count"] = json["dropped_frames"].size();
  }
  if (json.contains("gaps") && json["gaps"].is_array()) {
    nlohmann::json gaps = nlohmann::json::array();
    for (auto gap : json["gaps"]) {
      const std::int64_t gap_first = std::max(gap.value("first_frame", std::int64_t{0}), range.first);
      const std::int64_t gap_end = std::min(gap.value("first_frame", std::int64_t{0}) + gap.value("frames", std::int64_t{0}), range.end);
      if (gap_end <= gap_first) continue;
      gap["first_frame"] = gap_first - range.first;
      gap["frames"] = gap_end - gap_first;
      gaps.push_back(std::move(gap));
    }
    json["gaps"] = std::move(gaps);
  }
  std::int64_t events_dropped = 0;
  if (json.contains("events") && json["events"].is_array()) {
    nlohmann::json events = nlohmann::json::array();
    for (auto event : json["events"]) {
      const double t = event.value("time_s", 0.0) - shift_s;
      if (t < 0 || t > duration_s) {
        ++events_dropped;
        continue;
      }
      event["time_s"] = t;
      events.push_back(std::move(event));
    }
    json["events"] = std::move(events);
  }
  if (!json.contains("history") || !json["history"].is_array()) json["history"] = nlohmann::json::array();
  json["history"].push_back({{"stage", kTrimStage},
                             {"kept_first", range.first},
                             {"kept_last", range.end - 1},
                             {"frames_before", frames_before},
                             {"frames_after", range.frames()},
                             {"time_shift_s", shift_s},
                             {"events_dropped", events_dropped}});
  return json;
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

double TrimmedSeconds(const nlohmann::json& take_json) {
  double seconds = 0.0;
  if (const auto it = take_json.find("history"); it != take_json.end() && it->is_array())
    for (const auto& entry : *it)
      if (entry.is_object() && entry.value("stage", "") == kTrimStage) seconds += entry.value("time_shift_s", 0.0);
  return seconds;
}

}  // namespace facecap::viewer
