// The emulated tracker's takes: loading a session's takes, and turning a take into served frames
// (positions, residuals, unidentified markers, analog shares, the AnalogSingle snapshot, SMPTE).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>

#include "acquisition/qtm/tracker_server.h"
#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/registry.h"
#include "core/take_info.h"

namespace facecap::acq::qtm {
namespace {

// "HH:MM:SS:FF" → frame count at `fps`; nullopt when malformed.
std::optional<std::int64_t> ParseSmpte(const std::string& text, int fps) {
  int h = 0, m = 0, s = 0, f = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%d:%d:%d%*[:;]%d%c", &h, &m, &s, &f, &tail) != 4) return std::nullopt;
  if (h < 0 || h > 23 || m < 0 || m > 59 || s < 0 || s > 59 || f < 0 || f >= fps) return std::nullopt;
  return ((static_cast<std::int64_t>(h) * 60 + m) * 60 + s) * fps + f;
}

Timecode SmpteFromFrames(std::int64_t frames, int fps) {
  frames %= static_cast<std::int64_t>(24) * 3600 * fps;
  const auto f = static_cast<int>(frames % fps);
  const std::int64_t total_s = frames / fps;
  return Timecode::Smpte(static_cast<int>(total_s / 3600), static_cast<int>(total_s / 60 % 60),
                         static_cast<int>(total_s % 60), f);
}

bool IsUnlabelled(const core::Take& take) {
  const auto it = take.metadata.find("labelling");
  return it != take.metadata.end() && it->second == "unlabelled";
}

}  // namespace

std::vector<std::vector<int>> AnalogDevices(const core::Take& take) {
  std::map<double, std::vector<int>> by_rate;
  for (std::size_t c = 0; c < take.analog.size(); ++c) by_rate[take.analog[c].rate_hz].push_back(static_cast<int>(c));
  std::vector<std::vector<int>> devices;
  for (auto& [rate, channels] : by_rate)
    if (rate > 0) devices.push_back(std::move(channels));
  return devices;
}

std::int64_t EmulatedTracker::ServedFrameCount(const core::Take& take, double rate_hz) {
  if (rate_hz == take.rate_hz) return take.frame_count();
  return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor(take.duration_s() * rate_hz + 1e-9)));
}

ServedFrame EmulatedTracker::MakeFrame(const core::Take& take, std::int64_t index, double rate_hz) const {
  ServedFrame served;
  Frame& frame = served.frame;
  // The cameras sample the performance at the served rate: the take's row nearest that time.
  const std::int64_t row =
      rate_hz == take.rate_hz
          ? index
          : std::clamp<std::int64_t>(std::llround(static_cast<double>(index) * take.rate_hz / rate_hz), 0,
                                     take.frame_count() - 1);
  frame.frame_number = static_cast<std::uint32_t>(take.first_frame + index);
  // Timestamps run on the tracker's clock: from the capture start, or — for a take replayed from a
  // recorded session — from that session's clock zero (take.metadata["capture_start_s"]), so a
  // recording of the stream keeps the capture times the session's audio sync was laid out on.
  double clock_zero_s = 0.0;
  if (const auto it = take.metadata.find("capture_start_s"); it != take.metadata.end()) {
    double value = 0.0;
    if (io::ParseDouble(it->second, value) && std::isfinite(value) && value >= 0) clock_zero_s = value;
  }
  frame.timestamp_us = std::llround(clock_zero_s * 1e6 + static_cast<double>(index) * 1e6 / rate_hz);
  const int markers = take.marker_count();
  const float* p = take.positions.row(row).data();
  std::vector<float> residuals(static_cast<std::size_t>(markers), -1.0f);
  if (take.residuals.rows() == take.frame_count() && take.residuals.cols() == markers)
    for (int m = 0; m < markers; ++m) residuals[static_cast<std::size_t>(m)] = take.residuals(row, m);
  if (IsUnlabelled(take)) {
    // Tracks without identity: no labels, every present track an unidentified marker (id = track).
    for (int m = 0; m < markers; ++m) {
      if (std::isnan(p[3 * m]) || std::isnan(p[3 * m + 1]) || std::isnan(p[3 * m + 2])) continue;
      frame.unlabelled.push_back({p[3 * m], p[3 * m + 1], p[3 * m + 2], residuals[static_cast<std::size_t>(m)],
                                  static_cast<std::uint32_t>(m + 1)});
    }
  } else {
    // Labelled: every label every frame; a labelled take has no unidentified markers left over.
    frame.positions.assign(p, p + 3 * markers);
    frame.residuals = std::move(residuals);
  }
  const auto devices = AnalogDevices(take);
  for (std::size_t d = 0; d < devices.size(); ++d) {
    const core::AnalogChannel& lead = take.analog[static_cast<std::size_t>(devices[d].front())];
    const double per_frame = lead.rate_hz / rate_hz;
    // Integer sample boundaries from the index, not accumulated, so no sample is lost or doubled.
    const auto begin = static_cast<std::int64_t>(std::floor(static_cast<double>(index) * per_frame + 1e-9));
    auto end = static_cast<std::int64_t>(std::floor(static_cast<double>(index + 1) * per_frame + 1e-9));
    end = std::min<std::int64_t>(end, static_cast<std::int64_t>(lead.samples.size()));
    auto sample = [&](int channel, std::int64_t s) {
      const auto& samples = take.analog[static_cast<std::size_t>(channel)].samples;
      return s >= 0 && s < static_cast<std::int64_t>(samples.size()) ? samples[static_cast<std::size_t>(s)] : std::nanf("");
    };
    // AnalogSingle: the latest sample each channel has had by the end of this frame.
    AnalogBlock latest;
    latest.device_id = static_cast<std::uint32_t>(d + 1);
    latest.channel_count = static_cast<std::uint32_t>(devices[d].size());
    latest.samples_per_channel = 1;
    const std::int64_t last = std::min<std::int64_t>(end, static_cast<std::int64_t>(lead.samples.size())) - 1;
    latest.first_sample = static_cast<std::uint32_t>(std::max<std::int64_t>(last, 0));
    for (const int c : devices[d]) latest.samples.push_back(sample(c, last));
    served.analog_latest.latest.push_back(std::move(latest));
    if (end <= begin) continue;  // no samples this frame: the device is left out
    AnalogBlock block;
    block.device_id = static_cast<std::uint32_t>(d + 1);
    block.first_sample = static_cast<std::uint32_t>(begin);
    block.channel_count = static_cast<std::uint32_t>(devices[d].size());
    block.samples_per_channel = static_cast<std::uint32_t>(end - begin);
    for (const int c : devices[d])
      for (std::int64_t s = begin; s < end; ++s) block.samples.push_back(sample(c, s));
    frame.analog.push_back(std::move(block));
  }
  int fps = 30;
  std::optional<std::int64_t> start;
  if (const auto it = take.metadata.find("timecode_fps"); it != take.metadata.end()) fps = std::max(1, std::atoi(it->second.c_str()));
  if (const auto it = take.metadata.find("timecode"); it != take.metadata.end()) start = ParseSmpte(it->second, fps);
  const auto elapsed = static_cast<std::int64_t>(std::floor(static_cast<double>(index) / rate_hz * fps + 1e-9));
  frame.timecodes.push_back(SmpteFromFrames(start.value_or(0) + elapsed, fps));
  return served;
}

std::vector<core::Take> EmulatedTracker::LoadSessionTakes(const std::filesystem::path& session_dir, bool unlabelled,
                                                          const std::string& emotion) {
  const std::filesystem::path takes_dir = session_dir / "takes";
  if (!std::filesystem::is_directory(takes_dir))
    throw IoError(session_dir.string() + " is not a session folder (no takes/ inside; see docs/session-layout.md)");
  std::vector<std::filesystem::path> dirs;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(takes_dir, ec))
    if (entry.is_directory() && std::filesystem::exists(entry.path() / "take.json")) dirs.push_back(entry.path());
  std::sort(dirs.begin(), dirs.end());
  std::vector<core::Take> takes;
  const char* file = unlabelled ? "markers_unlabelled.c3d" : "markers.c3d";
  for (const auto& dir : dirs) {
    const core::TakeInfo info = core::TakeInfo::Load(dir / "take.json");
    if (!emotion.empty() && info.emotion != emotion) continue;
    if (!std::filesystem::exists(dir / file)) continue;
    core::Take take = io::ReadTake(dir / file);
    take.metadata["take_id"] = dir.filename().string();
    // The file's tracks carry no identity (a C3D file cannot say so itself).
    if (unlabelled) take.metadata["labelling"] = "unlabelled";
    if (info.timecode) take.metadata["timecode"] = *info.timecode;
    if (info.timecode_fps) take.metadata["timecode_fps"] = std::to_string(*info.timecode_fps);
    // The session's tracker clock, so frame timestamps (and a recording of them) keep capture times.
    if (info.capture_start_s) take.metadata["capture_start_s"] = io::FormatDouble(*info.capture_start_s);
    takes.push_back(std::move(take));
  }
  if (takes.empty())
    throw Error("no takes with " + std::string(file) + (emotion.empty() ? "" : " of emotion " + emotion) + " under " +
                takes_dir.string() + " (is this a session folder? see docs/session-layout.md)");
  return takes;
}

}  // namespace facecap::acq::qtm
