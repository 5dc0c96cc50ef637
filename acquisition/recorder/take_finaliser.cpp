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

// Frames in row order. Row = frame number minus the first one, except across a jump: frame
// numbers that move by more than max_gap_frames (either way) are not believed, so the frames
// after a jump follow on after the gap the host clock measured (at most max_gap_frames rows).
struct FrameJump {
  std::size_t frame = 0;  // index into frames of the first frame after the jump
  std::uint32_t from = 0, to = 0;
  std::int64_t gap_rows = 0;  // missing rows recorded for it
};

struct RowPlan {
  std::vector<std::size_t> order;   // indices into frames, sorted by row (stable)
  std::vector<std::int64_t> row;    // per entry of `order`; -1 for a duplicate or a row beyond the limit
  std::int64_t rows = 0;
  std::uint32_t first_number = 0;   // the tracker's number of row 0
  std::int64_t duplicates = 0;
  std::int64_t left_out = 0;        // frames beyond the rows the per-take limit allows
  std::vector<FrameJump> jumps;
};

std::int64_t MaxGapFrames(const RecorderOptions& options, double rate_hz) {
  if (options.max_gap_frames > 0) return options.max_gap_frames;
  return std::max<std::int64_t>(1, std::llround(kDefaultMaxGapSeconds * rate_hz));
}

// Rows per frame in arrival (file) order, jumps rebased; then sorted.
RowPlan PlanRows(const std::vector<Frame>& frames, std::int64_t max_gap, double rate_hz) {
  RowPlan plan;
  if (frames.empty()) return plan;
  std::vector<std::int64_t> row_of(frames.size());
  std::int64_t segment_base = 0, prev_row = 0;
  std::uint32_t segment_first = frames.front().frame_number, prev_number = segment_first;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const std::uint32_t number = frames[i].frame_number;
    const std::int64_t delta = static_cast<std::int64_t>(number) - prev_number;
    if (i > 0 && (delta > max_gap + 1 || delta < -(max_gap + 1))) {
      // How many frames the host clock says went by; a stamp missing on either side says none.
      std::int64_t gap = 0;
      const Frame &before = frames[i - 1], &after = frames[i];
      if (before.received_ns > 0 && after.received_ns > before.received_ns)
        gap = std::llround(static_cast<double>(after.received_ns - before.received_ns) * 1e-9 * rate_hz) - 1;
      gap = std::clamp<std::int64_t>(gap, 0, max_gap);
      segment_base = prev_row + 1 + gap;
      segment_first = number;
      plan.jumps.push_back({i, prev_number, number, gap});
    }
    row_of[i] = segment_base + (static_cast<std::int64_t>(number) - segment_first);
    prev_number = number;
    prev_row = row_of[i];
  }
  const std::int64_t lowest = *std::min_element(row_of.begin(), row_of.end());
  for (std::int64_t& r : row_of) r -= lowest;
  plan.order.resize(frames.size());
  std::iota(plan.order.begin(), plan.order.end(), std::size_t{0});
  std::stable_sort(plan.order.begin(), plan.order.end(), [&](std::size_t a, std::size_t b) { return row_of[a] < row_of[b]; });
  plan.first_number = frames[plan.order.front()].frame_number;
  std::int64_t last = -1;
  for (std::size_t i : plan.order) {
    const std::int64_t r = row_of[i];
    if (r == last) {
      ++plan.duplicates;
      plan.row.push_back(-1);
    } else {
      plan.row.push_back(r);
      last = r;
    }
  }
  plan.rows = last + 1;
  return plan;
}

// Keeps the first `max_rows` rows; the frames of later rows are left out (they stay in the journal).
void LimitRows(RowPlan& plan, std::int64_t max_rows) {
  if (plan.rows <= max_rows) return;
  for (std::int64_t& r : plan.row)
    if (r >= max_rows) {
      r = -1;
      ++plan.left_out;
    }
  plan.rows = max_rows;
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

// Samples per row of each announced analog channel (its rate over the frame rate, rounded: C3D
// stores a whole number of analog samples per frame).
std::vector<std::int64_t> AnalogPerRow(const StreamDescription& description, double rate_hz) {
  std::vector<std::int64_t> per_row;
  for (const auto& info : description.analog)
    per_row.push_back(std::max<std::int64_t>(0, std::llround(info.rate_hz / rate_hz)));
  return per_row;
}

// Analog channels: those the stream announced, a channel being (device, index within device) in
// the order of the description. Blocks unlike the announcement (StreamShape) are left out. A
// block's samples land at the position its running sample number gives (relative to the device's
// first block), so a dropped frame leaves a NaN hole rather than shifting every later sample;
// devices that do not count samples are placed by row.
void FillAnalog(const std::vector<Frame>& frames, const RowPlan& plan, const StreamDescription& description,
                core::Take& take, std::vector<std::string>& warnings) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::size_t> channel_of;
  std::map<std::uint32_t, std::uint32_t> channels_per_device;
  for (const auto& info : description.analog) {
    const std::uint32_t index = channels_per_device[info.device_id]++;
    channel_of[{info.device_id, index}] = take.analog.size();
    take.analog.push_back({info.name, info.unit, "", info.rate_hz, {}, 1.0, 0.0});
  }
  const std::vector<std::int64_t> per_row = AnalogPerRow(description, take.rate_hz);
  for (std::size_t c = 0; c < take.analog.size(); ++c)
    take.analog[c].samples.assign(static_cast<std::size_t>(take.frame_count() * per_row[c]), kNaN);
  const StreamShape shape(description);
  struct Device {
    std::int64_t base_row = -1;
    std::uint32_t base_sample = 0;
    bool counts = false;  // first_sample advances
  };
  std::map<std::uint32_t, Device> devices;
  std::int64_t clipped = 0, misshapen = 0;
  std::string first_problem;
  for (int pass = 0; pass < 2; ++pass) {  // 1st: each device's first block and whether it counts; 2nd: place
    for (std::size_t k = 0; k < plan.order.size(); ++k) {
      if (plan.row[k] < 0) continue;
      for (const auto& block : frames[plan.order[k]].analog) {
        if (std::string why = shape.BlockProblem(block); !why.empty()) {
          if (pass == 1 && misshapen++ == 0) first_problem = std::move(why);
          continue;
        }
        Device& d = devices[block.device_id];
        if (pass == 0) {
          if (d.base_row < 0) {
            d.base_row = plan.row[k];
            d.base_sample = block.first_sample;
          } else if (block.first_sample != d.base_sample) {
            d.counts = true;
          }
          continue;
        }
        const std::size_t spc = block.samples_per_channel;
        for (std::uint32_t c = 0; c < block.channel_count; ++c) {
          const std::size_t index = channel_of.at({block.device_id, c});
          auto& samples = take.analog[index].samples;
          // uint32 difference so a wrapping sample counter still places correctly.
          const std::int64_t start = d.counts ? d.base_row * per_row[index] +
                                                    static_cast<std::uint32_t>(block.first_sample - d.base_sample)
                                              : plan.row[k] * per_row[index];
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
  }
  if (misshapen > 0)
    warnings.push_back(fmt::format("{} analog blocks unlike the stream's announced analog devices were left out of "
                                   "markers.c3d (kept in the journal); the first: {}",
                                   misshapen, first_problem));
  if (clipped > 0)
    warnings.push_back(fmt::format("{} analog samples fell outside the take's frames and were left out of markers.c3d "
                                   "(kept in the journal)",
                                   clipped));
}

// The unlabelled tracks of the placed frames, in order of first appearance (at most 65535, a
// C3D file's limit).
std::map<std::uint32_t, int> TracksOf(const std::vector<Frame>& frames, const RowPlan& plan) {
  std::map<std::uint32_t, int> track_of;
  for (std::size_t k = 0; k < plan.order.size() && track_of.size() < kMaxStreamMarkers; ++k) {
    if (plan.row[k] < 0) continue;
    for (const auto& p : frames[plan.order[k]].unlabelled)
      if (track_of.size() < kMaxStreamMarkers) track_of.emplace(p.id, static_cast<int>(track_of.size()));
  }
  return track_of;
}

// Unlabelled points become tracks U<id>, in order of first appearance.
core::Take BuildUnlabelled(const std::vector<Frame>& frames, const RowPlan& plan, double rate_hz,
                           std::vector<std::string>& warnings) {
  const std::map<std::uint32_t, int> track_of = TracksOf(frames, plan);
  std::vector<std::string> names(track_of.size());
  for (const auto& [id, track] : track_of) names[static_cast<std::size_t>(track)] = fmt::format("U{}", id);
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

// Memory a take needs per row when finalised: per marker or track 3 floats of position, a
// residual, a camera mask and a flag byte in core::Take plus 16 bytes of markers.c3d as it is
// serialised; per analog sample 4 bytes each in the take and the file; per row a little for the
// dropped-frame list and take.json.
constexpr std::int64_t kBytesPerRow = 64;
constexpr std::int64_t kBytesPerMarkerRow = 12 + 4 + 1 + 1 + 16;
constexpr std::int64_t kBytesPerAnalogSample = 8;

bool InRange(double value, double low, double high) { return std::isfinite(value) && value >= low && value <= high; }

// The journal, or its first max_bytes when it is longer (recording stops a take at that size, so
// only a journal written otherwise gets here): a take is recovered up to the limit rather than
// failing to load for ever.
JournalContents ReadJournalWithin(const fs::path& path, std::uint64_t max_bytes, std::vector<std::string>& warnings) {
  std::error_code ec;
  const std::uint64_t size = fs::file_size(path, ec);
  if (ec || size <= max_bytes) return ReadJournal(path);
  JournalContents journal = ParseJournal(io::ReadFileHead(path, static_cast<std::size_t>(max_bytes)), path.string());
  const std::string note = fmt::format(
      "the journal has {} bytes, more than the per-take limit reads ({} bytes): the take holds the records of its "
      "first {} bytes, the rest stays in the journal",
      size, max_bytes, journal.valid_bytes);
  journal.stop_reason = journal.stop_reason.empty() ? note : note + "; reading stopped: " + journal.stop_reason;
  journal.file_bytes = size;  // take.json names the journal as it is on disk
  warnings.push_back(note);
  return journal;
}

// What of a journal's stream description a take can hold (journals written before the recorder
// checked descriptions may carry anything): labels beyond the C3D limit and analog devices with
// a rate out of range are left out, with a warning. A frame rate out of range leaves nothing to
// build: FormatError.
StreamDescription RecordableDescription(const StreamDescription& d, const std::string& journal_name,
                                        std::vector<std::string>& warnings) {
  if (!InRange(d.rate_hz, kMinStreamRateHz, kMaxStreamRateHz))
    throw FormatError::AtByte(journal_name, 16,
                              fmt::format("a stream rate_hz in [{:g}, {:g}] Hz in the header, not {:g}", kMinStreamRateHz,
                                          kMaxStreamRateHz, d.rate_hz));
  StreamDescription out = d;
  if (out.marker_names.size() > kMaxStreamMarkers) {
    warnings.push_back(fmt::format("the stream names {} labels; the take holds the first {} (the C3D limit), the "
                                   "journal keeps every coordinate",
                                   out.marker_names.size(), kMaxStreamMarkers));
    out.marker_names.resize(kMaxStreamMarkers);
  }
  // A device is kept whole or not at all: its blocks carry every channel of it.
  std::map<std::uint32_t, bool> device_ok;
  std::map<std::uint32_t, std::size_t> device_channels;
  for (const auto& channel : d.analog) {
    const bool ok = InRange(channel.rate_hz, kMinStreamRateHz, kMaxAnalogRateHz) &&
                    channel.rate_hz / d.rate_hz <= kMaxAnalogSamplesPerFrame;
    device_ok.emplace(channel.device_id, true).first->second &= ok;
    ++device_channels[channel.device_id];
  }
  std::size_t kept = 0;
  for (auto& [id, ok] : device_ok) {
    ok = ok && kept + device_channels[id] <= kMaxAnalogChannels;
    if (ok) kept += device_channels[id];
  }
  out.analog.clear();
  std::string first_left;
  for (const auto& channel : d.analog) {
    if (device_ok[channel.device_id]) out.analog.push_back(channel);
    else if (first_left.empty())
      first_left = fmt::format("\"{}\" of device {} at {:g} Hz", channel.name, channel.device_id, channel.rate_hz);
  }
  if (out.analog.size() < d.analog.size())
    warnings.push_back(fmt::format("{} of {} analog channels left out of markers.c3d (a rate not in [{:g}, {:g}] Hz, "
                                   "more than {:g} samples per frame, or more than {} channels), the first {}; the journal "
                                   "keeps their samples",
                                   d.analog.size() - out.analog.size(), d.analog.size(), kMinStreamRateHz,
                                   kMaxAnalogRateHz, kMaxAnalogSamplesPerFrame, kMaxAnalogChannels, first_left));
  return out;
}

}  // namespace

TakeSummary FinaliseTake(const fs::path& session_dir, const fs::path& take_dir, bool recovered,
                         const RecorderOptions& options) {
  options.Check();
  const fs::path journal_path = take_dir / kJournalFileName;
  TakeSummary summary;
  // Saturating: a limit near 2^64 means "no limit", not a wrapped-around small one.
  constexpr std::uint64_t kMax = std::numeric_limits<std::int64_t>::max();
  const std::uint64_t read_limit = std::min(options.max_take_bytes, kMax - kJournalHeaderAllowance) + kJournalHeaderAllowance;
  const JournalContents journal = ReadJournalWithin(journal_path, read_limit, summary.warnings);
  TakeInfo info = InfoFromJournal(journal, journal_path);
  summary.take_id = take_dir.filename().string();
  summary.take_dir = take_dir;
  summary.recovered = recovered;
  summary.journal_closed = journal.closed;
  summary.journal_stop_reason = journal.stop_reason;
  summary.frames_received = static_cast<std::int64_t>(journal.frames.size());
  const StreamDescription description = RecordableDescription(journal.description, journal_path.string(), summary.warnings);
  const double rate = description.rate_hz;

  const std::int64_t max_gap = MaxGapFrames(options, rate);
  RowPlan plan = PlanRows(journal.frames, max_gap, rate);
  // The per-take limit, before anything of the take's size is allocated.
  const std::vector<std::int64_t> analog_per_row = AnalogPerRow(description, rate);
  const std::int64_t bytes_per_row =
      kBytesPerRow +
      kBytesPerMarkerRow * static_cast<std::int64_t>(description.marker_names.size() + TracksOf(journal.frames, plan).size()) +
      kBytesPerAnalogSample * std::accumulate(analog_per_row.begin(), analog_per_row.end(), std::int64_t{0});
  const auto row_budget = static_cast<std::int64_t>(std::min(options.max_take_bytes, kMax / kTakeRowBytesPerJournalByte) *
                                                    kTakeRowBytesPerJournalByte);
  const std::int64_t max_rows = row_budget / bytes_per_row;
  const std::int64_t planned_rows = plan.rows;
  LimitRows(plan, max_rows);
  if (plan.left_out > 0)
    summary.warnings.push_back(fmt::format(
        "the take would need {} rows of {} bytes, more than the per-take limit allows ({} bytes of rows for "
        "max_take_bytes = {}): it holds the first {} rows, the {} frames after them stay in the journal",
        planned_rows, bytes_per_row, row_budget, options.max_take_bytes, plan.rows, plan.left_out));
  for (const FrameJump& jump : plan.jumps)
    summary.warnings.push_back(fmt::format(
        "frame numbers jumped from {} to {}, more than max_gap_frames = {}: not believed, the frames after it follow "
        "on after {} missing rows (the gap the host clock measured, at most max_gap_frames)",
        jump.from, jump.to, max_gap, jump.gap_rows));
  core::Take take(description.marker_names, plan.rows, rate);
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
  FillAnalog(journal.frames, plan, description, take, summary.warnings);

  const Frame* first = journal.frames.empty() ? nullptr : &journal.frames[plan.order.front()];
  // Events count from the first frame on the host clock, the only clock events and frames share.
  core::RecordingInfo recording;
  for (const auto& e : journal.events) {
    // Frames without a host stamp give events no reference: they are then placed at 0.
    const double t = first && first->received_ns != 0 ? static_cast<double>(e.received_ns - first->received_ns) * 1e-9 : 0.0;
    recording.events.push_back({t, EventKindName(e.kind), e.text});
  }
  for (const FrameJump& jump : plan.jumps) {
    const Frame& after = journal.frames[jump.frame];
    const double t = first && first->received_ns != 0 && after.received_ns != 0
                         ? static_cast<double>(after.received_ns - first->received_ns) * 1e-9
                         : 0.0;
    recording.events.push_back({t, "frame-jump",
                                fmt::format("frame numbers jumped from {} to {}; {} missing rows recorded", jump.from,
                                            jump.to, jump.gap_rows)});
  }
  std::stable_sort(recording.events.begin(), recording.events.end(),
                   [](const core::TakeEvent& a, const core::TakeEvent& b) { return a.time_s < b.time_s; });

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
