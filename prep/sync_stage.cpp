#include "prep/sync_stage.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <sstream>

#include "core/error.h"
#include "core/options.h"
#include "prep/capture_match.h"
#include "prep/sync_channel.h"
#include "prep/sync_detect.h"

namespace facecap::prep {
namespace {

namespace fs = std::filesystem;

constexpr std::size_t kMaxListed = 8;   // captures named in an error message

// What the stage needs from take.json, read once with clear errors.
struct TakeInfo {
  PrepTake* take = nullptr;
  std::int64_t frames = 0;
  double rate_hz = 0;
  double capture_start_s = 0;
  // The capture the tracker made (its sync pulses are in the audio): a take trimmed in the studio
  // holds only part of it, so it is matched by the capture's frame count and starts later in it.
  std::int64_t capture_frames = 0;
  double capture_origin_s = 0;  // tracker time of the capture's first frame
  std::string audio_file;
  std::string timecode;
  int timecode_fps = 0;
};

[[noreturn]] void Fail(const std::string& take_id, const std::string& what) {
  throw Error("take " + take_id + ", sync: " + what);
}

TakeInfo ReadTakeInfo(PrepTake& take) {
  const core::TakeInfo& record = take.info;
  TakeInfo info;
  info.take = &take;
  if (!record.capture_start_s) Fail(take.id, "take.json has no \"capture_start_s\" (the capture's start on the tracker clock)");
  if (!record.audio_file)
    Fail(take.id, "take.json has no \"audio_file\": the take was recorded without audio; record with an audio input "
                  "(facecap record --audio) or find it in a separate recording (facecap audio import SESSION FILE…)");
  info.frames = record.frames;
  info.rate_hz = record.rate_hz;
  info.capture_start_s = *record.capture_start_s;
  info.audio_file = *record.audio_file;
  info.timecode = record.timecode.value_or("");
  info.timecode_fps = record.timecode_fps.value_or(0);
  if (info.frames <= 0 || !(info.rate_hz > 0)) Fail(take.id, "take.json needs frames > 0 and rate_hz > 0");
  // A take trimmed in the studio is found by its whole capture.
  info.capture_frames = record.CaptureFrames();
  info.capture_origin_s = info.capture_start_s - static_cast<double>(record.TrimmedRows()) / info.rate_hz;
  return info;
}

// A problem with a whole audio file: every take in it fails with this reason.
struct FileProblem : Error {
  using Error::Error;
};

[[noreturn]] void FailFile(const std::string& what) { throw FileProblem(what); }

// One (audio time, tracker time) pair of the fit.
struct FitPoint {
  double audio_s = 0, tracker_s = 0;
  int file = 0;
  int take = -1;  // index into the takes (LTC: the take whose timecode anchors the frame)
};

// A capture found in the sync channel: its leading edges (pulses) or start and stop (start/stop).
struct Capture {
  std::vector<double> edges;  // samples
  std::int64_t frames = 0;
};

std::string Seconds(double s) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(s < 100 ? 2 : 0);
  out << s;
  return out.str();
}

std::string ListCaptures(const std::vector<Capture>& captures, double audio_rate) {
  std::string text;
  for (std::size_t c = 0; c < captures.size() && c < kMaxListed; ++c)
    text += (c ? ", " : "") + std::to_string(captures[c].frames) + " at " + Seconds(captures[c].edges.front() / audio_rate) + " s";
  if (captures.size() > kMaxListed) text += ", …";
  return text.empty() ? "none" : text;
}

// The least-squares clock model: y = audio − tracker = offset_f + drift · tracker. With one drift
// shared by all files the normal equations decouple: each offset is its file's mean minus drift
// times its mean tracker time, and the drift pools the within-file covariances.
struct ClockFit {
  std::vector<double> offsets;
  double drift = 0;  // fraction, not ppm
};

ClockFit SolveClock(const std::vector<FitPoint>& points, const std::vector<bool>& use, int files) {
  std::vector<double> n(files, 0), mean_t(files, 0), mean_y(files, 0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!use[i]) continue;
    const auto f = static_cast<std::size_t>(points[i].file);
    n[f] += 1;
    mean_t[f] += points[i].tracker_s;
    mean_y[f] += points[i].audio_s - points[i].tracker_s;
  }
  for (int f = 0; f < files; ++f)
    if (n[f] > 0) mean_t[f] /= n[f], mean_y[f] /= n[f];
  double stt = 0, sty = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!use[i]) continue;
    const auto f = static_cast<std::size_t>(points[i].file);
    const double dt = points[i].tracker_s - mean_t[f];
    stt += dt * dt;
    sty += dt * (points[i].audio_s - points[i].tracker_s - mean_y[f]);
  }
  ClockFit fit;
  fit.drift = stt > 0 ? sty / stt : 0.0;
  fit.offsets.resize(static_cast<std::size_t>(files));
  for (int f = 0; f < files; ++f) fit.offsets[f] = mean_y[f] - fit.drift * mean_t[f];
  return fit;
}

double Residual(const FitPoint& p, const ClockFit& fit) {
  return p.audio_s - (fit.offsets[static_cast<std::size_t>(p.file)] + p.tracker_s * (1.0 + fit.drift));
}

// Finds the captures of one file and the fit points of its takes.
class FileScanner {
 public:
  FileScanner(const SessionContext& session, const SyncOptions& options, int channel, std::vector<TakeInfo>& takes)
      : session_(session), options_(options), channel_(channel), takes_(takes) {}

  // Take index → 0-based capture index in its file (pulse modes).
  const std::map<int, int>& capture_of() const { return capture_of_; }

  // `members`: indices into takes_ of this file's takes, in capture order.
  FileSync Scan(const std::string& file, int file_index, const std::vector<int>& members, std::vector<FitPoint>& points) {
    const TakeInfo& first = takes_[static_cast<std::size_t>(members.front())];
    const fs::path path = session_.session_dir / file;
    if (!fs::exists(path))
      FailFile("audio file " + file + " not found (looked for " + path.string() + ")");
    // The sync channel is read where the file stores it, a window at a time (OpenSyncChannel);
    // RunSync's cuts then read their parts of the file again, from the page cache.
    std::optional<io::AudioReader> recording;
    std::unique_ptr<ChannelSource> channel;
    try {
      recording.emplace(path);
      if (channel_ >= recording->channel_count())
        FailFile("sync channel " + std::to_string(channel_ + 1) + " requested but " + file + " has " +
                 std::to_string(recording->channel_count()) + " channel(s)");
      channel = OpenSyncChannel(*recording, channel_);
    } catch (const FileProblem&) {
      throw;
    } catch (const Error& e) {
      FailFile(std::string("cannot read ") + file + ": " + e.what());
    }
    rate_ = recording->rate_hz();
    where_ = "channel " + std::to_string(channel_ + 1) + " of " + file + " (searched 0–" +
             Seconds(static_cast<double>(channel->count()) / rate_) + " s";
    FileSync sync;
    sync.audio_file = file;
    const auto before = points.size();
    // The channel is read as it is scanned: a file that cannot be read further fails its takes.
    try {
      if (options_.mode != SyncOptions::kLtc) ScanPulses(*channel, first, members, file_index, sync, points);
      if (sync.mode == SyncOptions::kAuto && (options_.mode == SyncOptions::kAuto || options_.mode == SyncOptions::kLtc))
        ScanLtc(*channel, members, file_index, sync, points);
    } catch (const FileProblem&) {
      throw;
    } catch (const Error& e) {
      points.resize(before);
      FailFile(std::string("cannot read ") + file + ": " + e.what());
    }
    if (sync.mode == SyncOptions::kAuto) {
      std::string searched = options_.mode == SyncOptions::kAuto ? "no pulse train, start/stop pulses or LTC"
                             : options_.mode == SyncOptions::kPulses ? "no pulse train"
                             : options_.mode == SyncOptions::kStartStop ? "no start/stop pulse pair"
                                                                        : "no LTC";
      std::ostringstream detail;
      detail << searched << " found in " << where_ << ", edge threshold " << threshold_ << " full scale, "
             << edge_count_ << " edges)";
      FailFile(detail.str());
    }
    sync.takes = static_cast<int>(members.size());
    sync.edges = static_cast<std::int64_t>(points.size() - before);
    return sync;
  }

 private:
  void ScanPulses(const ChannelSource& view, const TakeInfo& first, const std::vector<int>& members, int file_index,
                  FileSync& sync, std::vector<FitPoint>& points) {
    const double period = rate_ / first.rate_hz;
    const EdgeScan scan = DetectEdges(view);
    threshold_ = scan.threshold;
    edge_count_ = scan.edges.size();
    const int polarity = DetectPolarity(scan.edges, period);
    if (polarity == 0) return;
    std::vector<Capture> captures;
    SyncOptions::Mode mode = SyncOptions::kPulses;
    if (options_.mode != SyncOptions::kStartStop) {
      for (auto& train : GroupPulseTrains(LeadingEdges(scan.edges, polarity), period, options_.min_train_pulses))
        captures.push_back({std::move(train), 0});
      for (auto& c : captures) c.frames = static_cast<std::int64_t>(c.edges.size());
    }
    if (captures.empty() && options_.mode != SyncOptions::kPulses) {
      mode = SyncOptions::kStartStop;
      const std::vector<double> lone = IsolatedPulses(scan.edges, polarity, period, options_.isolation_s * rate_);
      for (std::size_t k = 0; k + 1 < lone.size(); k += 2)
        captures.push_back({{lone[k], lone[k + 1]}, std::llround((lone[k + 1] - lone[k]) / period)});
    }
    if (captures.empty()) return;
    sync.mode = mode;
    sync.polarity = polarity;
    sync.captures_found = static_cast<int>(captures.size());
    // Captures go to takes by frame count and by time: the takes' start differences on the
    // tracker clock must match their captures' on the audio clock (MatchCaptures, as `facecap
    // audio import` places takes), so an aborted capture — never saved as a take, perhaps as long
    // as the next one — is left over and reported, not taken.
    std::vector<double> starts;
    std::vector<MatchCandidate> candidates;
    for (std::size_t i = 0; i < members.size(); ++i) {
      const TakeInfo& take = takes_[static_cast<std::size_t>(members[i])];
      starts.push_back(take.capture_origin_s);
      for (std::size_t c = 0; c < captures.size(); ++c)
        if (captures[c].frames == take.capture_frames)
          candidates.push_back({static_cast<int>(i), static_cast<int>(c), captures[c].edges.front() / rate_});
    }
    const FileMatch match = MatchCaptures(starts, candidates, MatchRule{});
    std::vector<bool> used(captures.size(), false);
    for (std::size_t i = 0; i < members.size(); ++i) {
      const int t = members[i];
      const TakeInfo& take = takes_[static_cast<std::size_t>(t)];
      if (match.chosen[i] < 0) {
        const bool tied = !match.rivals.empty() && !match.rivals[i].empty();
        const bool any = std::any_of(candidates.begin(), candidates.end(),
                                     [&](const MatchCandidate& k) { return k.take == static_cast<int>(i); });
        const std::string what = tied ? " frames fit the other takes' times equally well"
                                 : any ? " frames at a time that fits the other takes'"
                                       : " frames";
        TakeFailed(t, std::string(tied ? "two captures of " : "no capture of ") + std::to_string(take.capture_frames) +
                          what + " in " + where_ + ", " + ToString(mode) + ", polarity " + (polarity > 0 ? "+" : "−") +
                          "); captures (frames at audio time): " + ListCaptures(captures, rate_));
        continue;
      }
      const std::size_t c = static_cast<std::size_t>(candidates[static_cast<std::size_t>(match.chosen[i])].capture);
      used[c] = true;
      const Capture& capture = captures[c];
      for (std::size_t k = 0; k < capture.edges.size(); ++k) {
        // Start/stop: the stop pulse marks the end of the last frame period.
        const double frame = mode == SyncOptions::kPulses ? static_cast<double>(k) : static_cast<double>(k * take.capture_frames);
        points.push_back({capture.edges[k] / rate_, take.capture_origin_s + frame / take.rate_hz, file_index, t});
      }
      capture_of_[t] = static_cast<int>(c);
    }
    for (std::size_t s = 0; s < captures.size(); ++s)
      if (!used[s])
        sync.unmatched_captures.push_back("capture " + std::to_string(s + 1) + ": " + std::to_string(captures[s].frames) +
                                          " frames at " + Seconds(captures[s].edges.front() / rate_) + " s");
  }

  // LTC: the decoded frames fall into runs whose timecode advanced with the audio (one run for a
  // generator that ran through the recording; one per stretch for one that was stopped, muted or
  // restarted between captures). Takes take runs in capture order, by their take.json timecode,
  // and each frame's tracker time comes from the nearest earlier take of its run — (its
  // capture_start_s, its timecode) — so a generator that restarted at another time between
  // captures still maps right, and a free-running one (where all anchors agree) as before.
  void ScanLtc(const ChannelSource& view, const std::vector<int>& members, int file_index, FileSync& sync,
               std::vector<FitPoint>& points) {
    const TakeInfo& anchor = takes_[static_cast<std::size_t>(members.front())];
    const int fps = anchor.timecode_fps > 0 ? anchor.timecode_fps : 30;
    if (TimecodeToFrames(anchor.timecode, fps) < 0) {
      if (options_.mode == SyncOptions::kLtc)
        FailFile("LTC needs take.json \"timecode\" (HH:MM:SS:FF), found \"" + anchor.timecode + "\"");
      return;
    }
    const std::vector<LtcFrame> frames = DecodeLtc(view, rate_, fps);
    const std::vector<LtcRun> runs = GroupLtcRuns(frames, rate_, fps);
    if (runs.empty()) return;
    sync.mode = SyncOptions::kLtc;
    sync.captures_found = static_cast<int>(frames.size());
    auto describe = [&](const LtcRun& run) {
      return frames[run.frames.front()].timecode + "–" + frames[run.frames.back()].timecode + " at " +
             Seconds(frames[run.frames.front()].position / rate_) + " s";
    };
    // Runs → the takes in them (indices into takes_, capture order); a run may hold several.
    std::vector<std::vector<int>> in_run(runs.size());
    std::size_t next = 0;
    for (int t : members) {
      const TakeInfo& take = takes_[static_cast<std::size_t>(t)];
      const std::int64_t start = TimecodeToFrames(take.timecode, fps);
      if (start < 0) {
        TakeFailed(t, "LTC needs take.json \"timecode\" (HH:MM:SS:FF), found \"" + take.timecode + "\"");
        continue;
      }
      const auto end = start + static_cast<std::int64_t>(std::floor(take.frames / take.rate_hz * fps));
      std::size_t r = next;
      while (r < runs.size() && (start > runs[r].last_frame || end < runs[r].first_frame)) ++r;
      if (r == runs.size()) {
        std::string found;
        for (std::size_t k = next; k < runs.size() && k < next + kMaxListed; ++k) found += (k > next ? ", " : "") + describe(runs[k]);
        if (runs.size() > next + kMaxListed) found += ", …";
        TakeFailed(t, "timecode " + take.timecode + " for " + std::to_string(take.frames) + " frames is not in the LTC of " +
                          where_ + "); decoded LTC runs from the previous take's on (timecodes at audio time): " +
                          (found.empty() ? "none" : found));
        continue;
      }
      in_run[r].push_back(t);
      next = r;
    }
    for (std::size_t r = 0; r < runs.size(); ++r) {
      if (in_run[r].empty()) {
        sync.unmatched_captures.push_back("LTC " + describe(runs[r]) + " (no take)");
        continue;
      }
      // libltc's start can be bits off where a frame could not be checked against a neighbour;
      // such frames stay out unless they are most of the run.
      const auto refined = std::count_if(runs[r].frames.begin(), runs[r].frames.end(),
                                         [&](std::size_t k) { return frames[k].refined; });
      const bool all = 2 * refined < static_cast<std::ptrdiff_t>(runs[r].frames.size());
      std::size_t a = 0;  // the anchoring take: the last one starting at or before the frame
      for (std::size_t k : runs[r].frames) {
        const LtcFrame& frame = frames[k];
        if (!frame.refined && !all) continue;
        while (a + 1 < in_run[r].size() &&
               TimecodeToFrames(takes_[static_cast<std::size_t>(in_run[r][a + 1])].timecode, fps) <= frame.frame_number)
          ++a;
        const TakeInfo& take = takes_[static_cast<std::size_t>(in_run[r][a])];
        const std::int64_t take_frame = TimecodeToFrames(take.timecode, fps);
        points.push_back({frame.position / rate_,
                          take.capture_start_s + static_cast<double>(frame.frame_number - take_frame) / fps, file_index,
                          in_run[r][a]});
      }
    }
  }

  const SessionContext& session_;
  const SyncOptions& options_;
  int channel_;
  std::vector<TakeInfo>& takes_;
  double rate_ = 0;
  std::string where_;
  double threshold_ = 0;
  std::size_t edge_count_ = 0;
  std::map<int, int> capture_of_;
  std::map<int, std::string> failed_;

 public:
  // Takes (indices into takes_) that could not be placed, with the reason.
  const std::map<int, std::string>& failed() const { return failed_; }
  void TakeFailed(int t, const std::string& what) {
    failed_[t] = "take " + takes_[static_cast<std::size_t>(t)].take->id + ", sync: " + what;
  }
};

}  // namespace

const char* ToString(SyncOptions::Mode mode) {
  switch (mode) {
    case SyncOptions::kAuto: return "auto";
    case SyncOptions::kPulses: return "pulse per frame";
    case SyncOptions::kStartStop: return "start/stop pulses";
    case SyncOptions::kLtc: return "LTC";
  }
  return "?";
}

void SyncOptions::Check() const {
  CheckOption(channel >= -1, "sync", "channel", channel, "must be >= -1 (-1 = session.json sync_channel)");
  CheckOption(max_jitter_ms > 0, "sync", "max_jitter_ms", max_jitter_ms, "must be > 0");
  CheckOption(min_train_pulses >= 2, "sync", "min_train_pulses", min_train_pulses, "must be >= 2");
  CheckOption(std::isfinite(isolation_s) && isolation_s > 0, "sync", "isolation_s", isolation_s, "must be > 0");
}

SessionSyncResult FitSessionSync(const SessionContext& session, std::vector<PrepTake*> takes_in_capture_order,
                                 const SyncOptions& options) {
  options.Check();
  SessionSyncResult result;
  if (takes_in_capture_order.empty()) return result;
  const int channel = options.channel >= 0 ? options.channel : session.info.sync_channel;
  if (channel < 0)
    Fail(takes_in_capture_order.front()->id, "session.json has no sync channel (sync_channel = -1) and none was given");
  // A take that cannot take part (no audio file, no capture start) fails alone.
  std::vector<TakeInfo> takes;
  for (PrepTake* take : takes_in_capture_order) {
    try {
      takes.push_back(ReadTakeInfo(*take));
    } catch (const Error& error) {
      result.failed_takes[take->id] = error.what();
    }
  }

  // Files in order of their first take; each file's takes keep capture order.
  std::vector<std::string> files;
  std::vector<std::vector<int>> members;
  for (std::size_t t = 0; t < takes.size(); ++t) {
    auto found = std::find(files.begin(), files.end(), takes[t].audio_file);
    if (found == files.end()) {
      files.push_back(takes[t].audio_file);
      members.emplace_back();
      found = files.end() - 1;
    }
    members[static_cast<std::size_t>(found - files.begin())].push_back(static_cast<int>(t));
  }

  // A file without usable sync fails its takes, a take without its capture fails alone; the rest
  // of the session is fitted.
  std::vector<FitPoint> points;
  FileScanner scanner(session, options, channel, takes);
  for (std::size_t f = 0; f < files.size(); ++f) {
    try {
      result.files.push_back(scanner.Scan(files[f], static_cast<int>(f), members[f], points));
    } catch (const FileProblem& problem) {
      FileSync failed;
      failed.audio_file = files[f];
      result.files.push_back(failed);
      for (int t : members[f]) scanner.TakeFailed(t, problem.what());
    }
  }
  for (const auto& [t, why] : scanner.failed()) result.failed_takes[takes[static_cast<std::size_t>(t)].take->id] = why;
  std::vector<bool> use(points.size(), true);
  for (std::size_t i = 0; i < points.size(); ++i)
    if (points[i].take >= 0 && scanner.failed().count(points[i].take)) use[i] = false;

  // Fit; LTC frames that decoded to a wrong timecode sit a frame or more off and are dropped
  // (one pass, at a tenth of an LTC frame). Pulse edges are never dropped: a bad one must show,
  // and a file whose worst edge exceeds max_jitter_ms fails its takes (refitting without it).
  ClockFit fit;
  double worst = 0;
  std::size_t worst_point = 0;
  auto solve = [&] {
    fit = SolveClock(points, use, static_cast<int>(files.size()));
    worst = 0;
    for (std::size_t i = 0; i < points.size(); ++i)
      if (use[i] && std::abs(Residual(points[i], fit)) > worst) worst = std::abs(Residual(points[i], fit)), worst_point = i;
  };
  const auto any_used = [&] { return std::find(use.begin(), use.end(), true) != use.end(); };
  if (any_used()) {
    solve();
    bool dropped = false;
    for (std::size_t i = 0; i < points.size(); ++i)
      if (use[i] && result.files[static_cast<std::size_t>(points[i].file)].mode == SyncOptions::kLtc &&
          std::abs(Residual(points[i], fit)) > 1.0 / 300)
        use[i] = false, dropped = true;
    if (dropped) solve();
  }
  while (any_used() && 1e3 * worst > options.max_jitter_ms) {
    const FitPoint& p = points[worst_point];
    std::ostringstream detail;
    detail << "clock fit residual " << 1e3 * worst << " ms at audio " << p.audio_s << " s of "
           << files[static_cast<std::size_t>(p.file)] << " exceeds max_jitter_ms = " << options.max_jitter_ms
           << ": a capture matched to the wrong take or a glitching sync line";
    const int bad_file = p.file;
    for (int t : members[static_cast<std::size_t>(bad_file)])
      if (!result.failed_takes.count(takes[static_cast<std::size_t>(t)].take->id))
        result.failed_takes[takes[static_cast<std::size_t>(t)].take->id] =
            "take " + takes[static_cast<std::size_t>(t)].take->id + ", sync: " + detail.str();
    for (std::size_t i = 0; i < points.size(); ++i)
      if (points[i].file == bad_file) use[i] = false;
    if (any_used()) solve();
  }
  // Nothing could be fitted: the session's sync fails as a whole, with the first take's reason.
  if (!any_used()) {
    if (!result.failed_takes.empty()) {
      const std::string& first = takes_in_capture_order.front()->id;
      throw Error(result.failed_takes.count(first) ? result.failed_takes.at(first) : result.failed_takes.begin()->second);
    }
    Fail(takes_in_capture_order.front()->id, "no sync edge to fit");
  }

  std::vector<double> sum2(files.size(), 0);
  std::vector<std::int64_t> count(files.size(), 0);
  double total2 = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!use[i]) continue;
    const double r = Residual(points[i], fit);
    const auto f = static_cast<std::size_t>(points[i].file);
    sum2[f] += r * r;
    ++count[f];
    total2 += r * r;
    result.files[f].jitter_max_ms = std::max(result.files[f].jitter_max_ms, 1e3 * std::abs(r));
    ++result.edges;
  }
  for (std::size_t f = 0; f < files.size(); ++f) {
    result.files[f].offset_s = fit.offsets[f];
    result.files[f].edges = count[f];
    result.files[f].jitter_rms_ms = count[f] ? 1e3 * std::sqrt(sum2[f] / static_cast<double>(count[f])) : 0;
  }
  result.drift_ppm = 1e6 * fit.drift;
  result.jitter_rms_ms = result.edges ? 1e3 * std::sqrt(total2 / static_cast<double>(result.edges)) : 0;
  result.jitter_max_ms = 1e3 * worst;

  for (std::size_t t = 0; t < takes.size(); ++t) {
    TakeInfo& info = takes[t];
    PrepTake& take = *info.take;
    if (result.failed_takes.count(take.id)) continue;
    const std::size_t f = static_cast<std::size_t>(std::find(files.begin(), files.end(), info.audio_file) - files.begin());
    const FileSync& file = result.files[f];
    take.audio_offset_s = fit.offsets[f] + info.capture_start_s * (1.0 + fit.drift);
    take.drift_ppm = result.drift_ppm;
    take.audio_file = info.audio_file;
    nlohmann::json details{{"step", "fit"},
                           {"mode", ToString(file.mode)},
                           {"audio_file", info.audio_file},
                           {"channel", channel},
                           {"offset_s", *take.audio_offset_s},
                           {"drift_ppm", take.drift_ppm},
                           {"edges_in_fit", result.edges},
                           {"jitter_rms_ms", result.jitter_rms_ms},
                           {"jitter_max_ms", result.jitter_max_ms}};
    if (file.polarity != 0) details["polarity"] = file.polarity > 0 ? "positive" : "negative";
    if (auto c = scanner.capture_of().find(static_cast<int>(t)); c != scanner.capture_of().end())
      details["capture"] = c->second + 1;
    if (info.capture_frames != info.frames) details["capture_frames"] = info.capture_frames;
    take.AddHistory(core::Stage::kSync, std::move(details));
  }
  return result;
}

}  // namespace facecap::prep
