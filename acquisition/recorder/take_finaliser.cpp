// FinaliseTake: journal.fcj → markers.c3d (+ markers_unlabelled.c3d) + take.json + catalog row.
// Shared by TakeRecorder::Finish and RecoverSession so a recovered take is built exactly like a
// finished one.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include <fmt/format.h>

#include "acquisition/catalog/catalog.h"
#include "acquisition/recorder/recorder.h"
#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/c3d.h"
#include "core/io/file_util.h"
#include "core/take.h"

namespace facecap::acq {
namespace {

namespace fs = std::filesystem;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

std::string EventKindName(SourceEvent::Kind kind) {
  switch (kind) {
    case SourceEvent::Kind::kCaptureStarted: return "capture-started";
    case SourceEvent::Kind::kCaptureStopped: return "capture-stopped";
    case SourceEvent::Kind::kConnectionLost: return "connection-lost";
    case SourceEvent::Kind::kReconnected: return "reconnected";
    case SourceEvent::Kind::kOther: break;
  }
  return "other";
}

// Frames in row order: the row of a frame is its frame number minus the first one.
struct RowPlan {
  std::vector<std::size_t> order;   // indices into frames, sorted by frame number (stable)
  std::vector<std::int64_t> row;    // per entry of `order`; -1 for a duplicate
  std::int64_t rows = 0;
  std::uint32_t first_number = 0;
  std::int64_t duplicates = 0;
};

RowPlan PlanRows(const std::vector<Frame>& frames, std::int64_t max_rows, const std::string& take_id) {
  RowPlan plan;
  plan.order.resize(frames.size());
  std::iota(plan.order.begin(), plan.order.end(), std::size_t{0});
  std::stable_sort(plan.order.begin(), plan.order.end(),
                   [&](std::size_t a, std::size_t b) { return frames[a].frame_number < frames[b].frame_number; });
  if (frames.empty()) return plan;
  plan.first_number = frames[plan.order.front()].frame_number;
  plan.rows = static_cast<std::int64_t>(frames[plan.order.back()].frame_number) - plan.first_number + 1;
  if (plan.rows > max_rows)
    throw Error(fmt::format("take \"{}\": frame numbers run from {} to {} ({} rows), more than max_rows = {}; the "
                            "journal is kept unchanged",
                            take_id, plan.first_number, frames[plan.order.back()].frame_number, plan.rows, max_rows));
  std::int64_t last = -1;
  for (std::size_t i : plan.order) {
    const std::int64_t r = static_cast<std::int64_t>(frames[i].frame_number) - plan.first_number;
    if (r == last) {
      ++plan.duplicates;
      plan.row.push_back(-1);
    } else {
      plan.row.push_back(r);
      last = r;
    }
  }
  return plan;
}

void FillLabelled(const std::vector<Frame>& frames, const RowPlan& plan, core::Take& take,
                  std::vector<std::string>& warnings) {
  const int markers = take.marker_count();
  std::int64_t misshapen = 0;
  for (std::size_t k = 0; k < plan.order.size(); ++k) {
    if (plan.row[k] < 0) continue;
    const Frame& f = frames[plan.order[k]];
    const std::int64_t r = plan.row[k];
    if (f.positions.size() != 3 * static_cast<std::size_t>(markers)) ++misshapen;
    for (int m = 0; m < markers; ++m) {
      const std::size_t p = 3 * static_cast<std::size_t>(m);
      if (p + 3 > f.positions.size()) break;
      const float x = f.positions[p], y = f.positions[p + 1], z = f.positions[p + 2];
      if (std::isnan(x) || std::isnan(y) || std::isnan(z)) continue;
      take.Position(r, m) = Eigen::Vector3f(x, y, z);
      take.residuals(r, m) = static_cast<std::size_t>(m) < f.residuals.size() ? f.residuals[static_cast<std::size_t>(m)] : -1.0f;
      take.flags(r, m) = core::kMeasured;
    }
  }
  if (misshapen > 0)
    warnings.push_back(fmt::format("{} frames did not carry 3 × {} coordinates; extra values are ignored and missing "
                                   "ones stored as missing (the journal keeps them as received)",
                                   misshapen, markers));
}

// Analog channels from the frames' blocks. A channel is (device, index within device) in the order
// of the stream description. A block's samples land at the position its running sample number
// gives (relative to the device's first block), so a dropped frame leaves a NaN hole rather than
// shifting every later sample; devices that do not count samples are placed by row.
void FillAnalog(const std::vector<Frame>& frames, const RowPlan& plan, const StreamDescription& description,
                core::Take& take, std::vector<std::string>& warnings) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::size_t> channel_of;
  std::map<std::uint32_t, std::uint32_t> channels_per_device;
  for (const auto& info : description.analog) {
    const std::uint32_t index = channels_per_device[info.device_id]++;
    channel_of[{info.device_id, index}] = take.analog.size();
    take.analog.push_back({info.name, info.unit, "", info.rate_hz, {}, 1.0, 0.0});
  }
  struct Device {
    std::int64_t base_row = -1;
    std::uint32_t base_sample = 0;
    bool counts = false;  // first_sample advances
    std::int64_t per_frame = 0;
  };
  std::map<std::uint32_t, Device> devices;
  for (std::size_t k = 0; k < plan.order.size(); ++k) {
    if (plan.row[k] < 0) continue;
    for (const auto& block : frames[plan.order[k]].analog) {
      Device& d = devices[block.device_id];
      if (d.base_row < 0) {
        d.base_row = plan.row[k];
        d.base_sample = block.first_sample;
        d.per_frame = block.samples_per_channel;
      } else if (block.first_sample != d.base_sample) {
        d.counts = true;
      }
      for (std::uint32_t c = 0; c < block.channel_count; ++c) {
        if (channel_of.count({block.device_id, c})) continue;
        channel_of[{block.device_id, c}] = take.analog.size();
        take.analog.push_back({fmt::format("Analog{}.{}", block.device_id, c + 1), "", "",
                               block.samples_per_channel * take.rate_hz, {}, 1.0, 0.0});
      }
    }
  }
  if (take.analog.empty()) return;
  // Samples per frame of a channel: from its rate when known, else from its device's blocks.
  std::vector<std::int64_t> per_frame(take.analog.size(), 0);
  for (const auto& [key, index] : channel_of) {
    auto& channel = take.analog[index];
    if (channel.rate_hz <= 0 && devices.count(key.first)) channel.rate_hz = devices[key.first].per_frame * take.rate_hz;
    per_frame[index] = std::max<std::int64_t>(0, std::llround(channel.rate_hz / take.rate_hz));
    channel.samples.assign(static_cast<std::size_t>(take.frame_count() * per_frame[index]), kNaN);
  }
  std::int64_t clipped = 0, malformed = 0;
  for (std::size_t k = 0; k < plan.order.size(); ++k) {
    if (plan.row[k] < 0) continue;
    for (const auto& block : frames[plan.order[k]].analog) {
      const std::size_t spc = block.samples_per_channel;
      if (block.samples.size() != static_cast<std::size_t>(block.channel_count) * spc) {
        ++malformed;
        continue;
      }
      const Device& d = devices[block.device_id];
      for (std::uint32_t c = 0; c < block.channel_count; ++c) {
        const std::size_t index = channel_of[{block.device_id, c}];
        auto& samples = take.analog[index].samples;
        // uint32 difference so a wrapping sample counter still places correctly.
        const std::int64_t start = d.counts ? d.base_row * per_frame[index] +
                                                  static_cast<std::uint32_t>(block.first_sample - d.base_sample)
                                            : plan.row[k] * per_frame[index];
        for (std::size_t s = 0; s < spc; ++s) {
          const std::int64_t at = start + static_cast<std::int64_t>(s);
          if (at < 0 || at >= static_cast<std::int64_t>(samples.size())) {
            ++clipped;
            continue;
          }
          samples[static_cast<std::size_t>(at)] = block.samples[c * spc + s];
        }
      }
    }
  }
  if (malformed > 0)
    warnings.push_back(fmt::format("{} analog blocks had a sample count that does not match channels × samples; "
                                   "left out of markers.c3d (kept in the journal)",
                                   malformed));
  if (clipped > 0)
    warnings.push_back(fmt::format("{} analog samples fell outside the take's frames and were left out of markers.c3d "
                                   "(kept in the journal)",
                                   clipped));
}

// Unlabelled points become tracks U<id>, in order of first appearance.
core::Take BuildUnlabelled(const std::vector<Frame>& frames, const RowPlan& plan, double rate_hz,
                           std::vector<std::string>& warnings) {
  std::map<std::uint32_t, int> track_of;
  std::vector<std::string> names;
  for (std::size_t k = 0; k < plan.order.size(); ++k) {
    if (plan.row[k] < 0) continue;
    for (const auto& p : frames[plan.order[k]].unlabelled)
      if (!track_of.count(p.id) && names.size() < 65535) {
        track_of[p.id] = static_cast<int>(names.size());
        names.push_back(fmt::format("U{}", p.id));
      }
  }
  core::Take take(names, names.empty() ? 0 : plan.rows, rate_hz);
  if (names.empty()) return take;
  std::int64_t skipped = 0;
  for (std::size_t k = 0; k < plan.order.size(); ++k) {
    if (plan.row[k] < 0) continue;
    for (const auto& p : frames[plan.order[k]].unlabelled) {
      const auto it = track_of.find(p.id);
      if (it == track_of.end()) {
        ++skipped;
        continue;
      }
      take.Position(plan.row[k], it->second) = Eigen::Vector3f(p.x, p.y, p.z);
      take.residuals(plan.row[k], it->second) = p.residual;
      take.flags(plan.row[k], it->second) = core::kMeasured;
    }
  }
  if (skipped > 0) warnings.push_back(fmt::format("{} unlabelled points beyond 65535 tracks left out", skipped));
  return take;
}

std::vector<core::TakeGap> Gaps(const core::Take& take, const std::vector<bool>& filled) {
  std::vector<core::TakeGap> gaps;
  for (int m = 0; m < take.marker_count(); ++m) {
    std::int64_t start = -1;
    bool occluded = false;
    for (std::int64_t r = 0; r <= take.frame_count(); ++r) {
      const bool missing = r < take.frame_count() && !take.IsPresent(r, m);
      if (missing) {
        if (start < 0) start = r, occluded = false;
        occluded = occluded || filled[static_cast<std::size_t>(r)];
      } else if (start >= 0) {
        // Runs made only of dropped rows are reported as dropped_frames, not as occlusions.
        if (occluded) gaps.push_back({take.marker_names[static_cast<std::size_t>(m)], start, r - start, "occluded"});
        start = -1;
      }
    }
  }
  return gaps;
}

// The take's own audio (journal AUDI records) → recording.wav; take.json names it as the take's
// audio_file, with where frame 0 lies in it by the host clock (prep's sync refines that).
void WriteRecordedAudio(const JournalContents& journal, const Frame* first, const fs::path& take_dir,
                        const RecorderOptions& options, TakeInfo& info, core::RecordingInfo& recording,
                        TakeSummary& summary) {
  if (!journal.audio) return;
  if (journal.audio_blocks.empty()) {
    summary.warnings.push_back("the audio input (" + journal.audio->source +
                               ") delivered no audio during the take: the take has markers only");
    return;
  }
  TakeAudio assembled = AssembleTakeAudio(journal.audio_blocks, journal.audio->format, first, options.audio);
  for (auto& warning : assembled.warnings) summary.warnings.push_back(std::move(warning));
  io::WriteAudio(assembled.audio, take_dir / kTakeRecordingFileName, io::AudioEncoding::kFloat32);
  const std::string file = (fs::path("takes") / take_dir.filename() / kTakeRecordingFileName).generic_string();
  if (info.audio_file && *info.audio_file != file)
    summary.warnings.push_back("audio_file " + *info.audio_file + " replaced by the take's own recording " + file);
  info.audio_file = file;
  recording.audio_rate_hz = assembled.audio.rate_hz;
  recording.audio_samples = assembled.audio.frame_count();
  recording.audio_offset_estimate_s = assembled.frame0_offset_s;
  summary.audio_samples = assembled.audio.frame_count();
  summary.audio_offset_estimate_s = assembled.frame0_offset_s;
}

// The take record the recorder began with, from the journal header. Journals written before take
// records were typed carried only what was known when the take began (no rate or frames, an
// empty audio_file and timecode_fps 0 for "unknown").
TakeInfo InfoFromJournal(const JournalContents& journal, const fs::path& journal_path) {
  nlohmann::json meta = nlohmann::json::parse(journal.metadata.dump());
  if (!meta.is_object()) meta = nlohmann::json::object();
  if (!meta.contains("take_id")) meta["take_id"] = journal_path.parent_path().filename().string();  // header lost
  if (!meta.contains("rate_hz")) meta["rate_hz"] = journal.description.rate_hz;
  if (!meta.contains("frames")) meta["frames"] = 0;
  if (const auto fps = meta.find("timecode_fps"); fps != meta.end() && fps->is_number() && fps->get<double>() == 0)
    meta.erase(fps);
  return TakeInfo::FromJson(meta, journal_path.string() + " (header metadata)");
}

void UpdateCatalog(const fs::path& session_dir, const TakeInfo& info) {
  Catalog catalog = Catalog::Open(session_dir);
  TakeRow row;
  if (const auto existing = catalog.FindTake(info.take_id)) row = *existing;  // keeps a user's status/notes
  else row.notes = info.notes;
  UpdateRowFromTake(info, row);
  catalog.UpsertTake(row);
  catalog.ReplaceEvents(row.id, EventRowsOfTake(info));
}

}  // namespace

TakeSummary FinaliseTake(const fs::path& session_dir, const fs::path& take_dir, bool recovered,
                         const RecorderOptions& options) {
  const JournalContents journal = ReadJournal(take_dir / kJournalFileName);
  TakeInfo info = InfoFromJournal(journal, take_dir / kJournalFileName);
  TakeSummary summary;
  summary.take_id = take_dir.filename().string();
  summary.take_dir = take_dir;
  summary.recovered = recovered;
  summary.journal_closed = journal.closed;
  summary.journal_stop_reason = journal.stop_reason;
  summary.frames_received = static_cast<std::int64_t>(journal.frames.size());
  const double rate = journal.description.rate_hz;
  if (!(std::isfinite(rate) && rate > 0))
    throw FormatError::AtByte((take_dir / kJournalFileName).string(), 16, "a stream rate_hz > 0 in the header");

  const RowPlan plan = PlanRows(journal.frames, options.max_rows, summary.take_id);
  core::Take take(journal.description.marker_names, plan.rows, rate);
  take.first_frame = 1;
  take.metadata["manufacturer.Software"] = "facecap recorder";
  FillLabelled(journal.frames, plan, take, summary.warnings);
  std::vector<bool> filled(static_cast<std::size_t>(plan.rows), false);
  for (std::int64_t r : plan.row)
    if (r >= 0) filled[static_cast<std::size_t>(r)] = true;
  std::vector<std::int64_t> dropped;
  for (std::int64_t r = 0; r < plan.rows; ++r)
    if (!filled[static_cast<std::size_t>(r)]) dropped.push_back(r);
  summary.rows = plan.rows;
  summary.dropped_frames = static_cast<std::int64_t>(dropped.size());
  summary.duplicate_frames = plan.duplicates;
  summary.duration_s = take.duration_s();
  FillAnalog(journal.frames, plan, journal.description, take, summary.warnings);

  const Frame* first = journal.frames.empty() ? nullptr : &journal.frames[plan.order.front()];
  // Events count from the first frame on the host clock, the only clock events and frames share.
  core::RecordingInfo recording;
  for (const auto& e : journal.events) {
    // Frames without a host stamp give events no reference: they are then placed at 0.
    const double t = first && first->received_ns != 0 ? static_cast<double>(e.received_ns - first->received_ns) * 1e-9 : 0.0;
    recording.events.push_back({t, EventKindName(e.kind), e.text});
  }

  try {
    io::WriteC3d(take, take_dir / "markers.c3d");
  } catch (const IoError&) {
    throw;
  } catch (const Error& e) {
    if (take.analog.empty()) throw;
    summary.warnings.push_back(fmt::format("analog channels left out of markers.c3d ({}); they are kept in the journal",
                                           e.what()));
    take.analog.clear();
    io::WriteC3d(take, take_dir / "markers.c3d");
  }
  const core::Take unlabelled = BuildUnlabelled(journal.frames, plan, rate, summary.warnings);
  if (unlabelled.marker_count() > 0) io::WriteC3d(unlabelled, take_dir / "markers_unlabelled.c3d");
  WriteRecordedAudio(journal, first, take_dir, options, info, recording, summary);

  info.take_id = summary.take_id;
  info.rate_hz = rate;
  info.frames = plan.rows;
  info.first_frame = take.first_frame;
  info.capture_start_s = first ? static_cast<double>(first->timestamp_us) * 1e-6 : 0.0;
  info.timecode.reset();
  if (first)
    for (const auto& tc : first->timecodes)
      if (tc.kind == Timecode::Kind::kSmpte) {
        info.timecode = fmt::format("{:02}:{:02}:{:02}:{:02}", tc.hours(), tc.minutes(), tc.seconds(), tc.frame());
        break;
      }
  info.markers = "markers.c3d";
  if (unlabelled.marker_count() > 0) info.markers_unlabelled = "markers_unlabelled.c3d";
  info.dropped_frames = std::move(dropped);
  info.gaps = Gaps(take, filled);
  info.status = "recorded";
  recording.tracker_first_frame = plan.first_number;
  recording.dropped_frame_count = summary.dropped_frames;
  recording.duplicate_frames = summary.duplicate_frames;
  recording.recovered = recovered;
  recording.journal = kJournalFileName;
  recording.journal_bytes = journal.file_bytes;  // RecoverSession: finalised from this very journal
  recording.journal_closed = journal.closed;
  recording.journal_stop_reason = journal.stop_reason;
  recording.warnings = summary.warnings;
  info.recording = std::move(recording);
  info.history.clear();
  info.AddHistory(core::Stage::kRecord, {{"started_utc", journal.created_utc}, {"frames_received", summary.frames_received}});
  if (recovered) {
    nlohmann::json details = {{"journal_closed", journal.closed},
                              {"frames_recovered", summary.frames_received},
                              {"stop_reason", journal.stop_reason}};
    details.update(journal.DamageDetails());  // skipped bytes, records and ranges; header repair
    info.AddHistory(core::Stage::kRecover, std::move(details));
  }
  info.Save(take_dir / "take.json");

  if (options.update_catalog) {
    try {
      UpdateCatalog(session_dir, info);
    } catch (const Error& e) {
      summary.warnings.push_back(fmt::format("catalog not updated ({}); rebuild it from the take files", e.what()));
    }
  }
  return summary;
}

}  // namespace facecap::acq
