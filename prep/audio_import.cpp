#include "prep/audio_import.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <tuple>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/file_util.h"
#include "core/options.h"
#include "core/session.h"
#include "core/take_info.h"
#include "prep/sync_channel.h"
#include "prep/sync_detect.h"

namespace facecap::prep {
namespace {

namespace fs = std::filesystem;

// What counts as a capture must be what the sync stage counts (prep/sync_stage.cpp keeps these
// private), or prep would not find what the import found.
constexpr int kMinTrainPulses = 16;
constexpr double kIsolationS = 1.0;
constexpr std::size_t kListed = 6;  // captures named in one message

// Seconds a studio trim cut from the start of the take's capture (0 when never trimmed).
double SecondsTrimmed(const core::TakeInfo& info) {
  return info.rate_hz > 0 ? static_cast<double>(info.TrimmedRows()) / info.rate_hz : 0.0;
}

std::string Seconds(double s) { return std::abs(s) < 100 ? fmt::format("{:.2f}", s) : fmt::format("{:.1f}", s); }

}  // namespace

namespace {

// --- Scanning one file -----------------------------------------------------------------------

struct Capture {
  std::int64_t frames = 0;   // pulses and start/stop
  double start_s = 0;        // first leading edge / start pulse / first LTC frame
  std::string what;          // "215 frames at 12.30 s", "LTC 10:00:01:00–10:00:09:12 at 1.20 s"
  std::string text;          // "capture 3: " + what
  // LTC: the run's frames (timecode frame number, audio s) in audio order.
  std::vector<std::pair<std::int64_t, double>> ltc;
};

struct Scan {
  SyncOptions::Mode mode = SyncOptions::kAuto;
  int polarity = 0, fps = 0;
  double duration_s = 0;
  std::vector<Capture> captures;
};

struct TakeEntry {
  core::TakeInfo info;
  fs::path path;
  double start_s = 0;
  bool usable = false;  // loaded, with capture_start_s
  ImportedTake report;
};

// Reads the sync channel of `path` (window by window where it can, prep/sync_channel.h) and finds
// its captures; throws Error naming the file and what was searched.
Scan ScanFile(const fs::path& path, int channel, SyncOptions::Mode mode, double marker_rate_hz, int fps) {
  const io::AudioReader audio(path);
  if (channel >= audio.channel_count())
    throw Error(path.string() + " has " + std::to_string(audio.channel_count()) + " channel(s), but the sync is in channel " +
                std::to_string(channel + 1) + ": give the right one with --channel (0-based) or fix session.json sync_channel");
  const std::unique_ptr<ChannelSource> sync = OpenSyncChannel(audio, channel);
  const ChannelSource& view = *sync;
  const double rate = audio.rate_hz(), period = rate / marker_rate_hz;
  Scan scan;
  scan.duration_s = static_cast<double>(view.count()) / rate;
  std::string searched;
  if (mode != SyncOptions::kLtc) {
    const EdgeScan edges = DetectEdges(view);
    searched = fmt::format("{} edges above {:.2g} full scale", edges.edges.size(), edges.threshold);
    scan.polarity = DetectPolarity(edges.edges, period);
    if (scan.polarity != 0 && mode != SyncOptions::kStartStop) {
      for (auto& train : GroupPulseTrains(LeadingEdges(edges.edges, scan.polarity), period, kMinTrainPulses))
        scan.captures.push_back({static_cast<std::int64_t>(train.size()), train.front() / rate, "", "", {}});
      if (!scan.captures.empty()) scan.mode = SyncOptions::kPulses;
    }
    if (scan.polarity != 0 && scan.captures.empty() && mode != SyncOptions::kPulses) {
      const std::vector<double> lone = IsolatedPulses(edges.edges, scan.polarity, period, kIsolationS * rate);
      for (std::size_t k = 0; k + 1 < lone.size(); k += 2)
        scan.captures.push_back({std::llround((lone[k + 1] - lone[k]) / period), lone[k] / rate, "", "", {}});
      if (!scan.captures.empty()) scan.mode = SyncOptions::kStartStop;
    }
  }
  if (scan.captures.empty() && (mode == SyncOptions::kAuto || mode == SyncOptions::kLtc) && fps > 0) {
    const std::vector<LtcFrame> frames = DecodeLtc(view, rate, fps);
    for (const LtcRun& run : GroupLtcRuns(frames, rate, fps)) {
      Capture capture;
      for (std::size_t k : run.frames) capture.ltc.push_back({frames[k].frame_number, frames[k].position / rate});
      capture.start_s = capture.ltc.front().second;
      capture.what = "LTC " + frames[run.frames.front()].timecode + "–" + frames[run.frames.back()].timecode;
      scan.captures.push_back(std::move(capture));
    }
    if (!scan.captures.empty()) scan.mode = SyncOptions::kLtc, scan.fps = fps, scan.polarity = 0;
    searched += fmt::format("{}{} LTC frames at {} fps", searched.empty() ? "" : ", ", frames.size(), fps);
  } else if (scan.captures.empty() && mode != SyncOptions::kPulses && mode != SyncOptions::kStartStop) {
    searched += std::string(searched.empty() ? "" : ", ") + "no LTC tried (no take has a timecode)";
  }
  if (scan.mode == SyncOptions::kAuto)
    throw Error("no " + std::string(mode == SyncOptions::kAuto ? "pulse train, start/stop pulses or LTC" : ToString(mode)) +
                " found in channel " + std::to_string(channel + 1) + " of " + path.string() + " (searched 0–" +
                Seconds(scan.duration_s) + " s: " + searched + "); check that this is a recording of the session with the "
                "tracker's sync in that channel (session.json sync_channel, or --channel)");
  for (std::size_t c = 0; c < scan.captures.size(); ++c) {
    Capture& capture = scan.captures[c];
    capture.what = (scan.mode == SyncOptions::kLtc ? capture.what : std::to_string(capture.frames) + " frames") + " at " +
                   Seconds(capture.start_s) + " s";
    capture.text = "capture " + std::to_string(c + 1) + ": " + capture.what;
  }
  return scan;
}

// Where take `take` (frame 0 at timecode frame `tc`) lies in LTC run `capture`, if the run holds
// all of it (a frame lost at either end to the decoder is allowed).
std::optional<double> LtcFrame0(const Capture& capture, std::int64_t tc, double take_frames, int fps) {
  if (capture.ltc.empty() || capture.ltc.front().first > tc + 1 || capture.ltc.back().first + 2 < tc + take_frames) return {};
  auto it = std::lower_bound(capture.ltc.begin(), capture.ltc.end(), tc, [](const auto& f, std::int64_t n) { return f.first < n; });
  if (it == capture.ltc.end() || (it != capture.ltc.begin() && tc - std::prev(it)->first < it->first - tc)) it = std::prev(it);
  return it->second + static_cast<double>(tc - it->first) / fps;
}

// One given file after scanning and matching.
struct FileResult {
  Scan scan;
  std::vector<MatchCandidate> candidates;
  FileMatch match;
};

FileResult MatchFile(Scan scan, const std::vector<TakeEntry>& takes, const std::string& stem, const AudioImportOptions& options,
                     const JobControl& job) {
  FileResult result;
  result.scan = std::move(scan);
  const Scan& s = result.scan;
  std::multimap<std::int64_t, int> by_frames;
  for (int c = 0; c < static_cast<int>(s.captures.size()); ++c) by_frames.emplace(s.captures[c].frames, c);
  MatchRule rule;
  rule.max_drift_ppm = options.max_drift_ppm;
  rule.tolerance_s = 1e-3 * options.tolerance_ms + (s.mode == SyncOptions::kLtc ? 1.0 / s.fps : 0.0);
  rule.one_take_per_capture = s.mode != SyncOptions::kLtc;
  std::vector<double> starts;
  for (int t = 0; t < static_cast<int>(takes.size()); ++t) {
    const TakeEntry& take = takes[t];
    starts.push_back(take.start_s);
    if (!take.usable) continue;
    if (take.info.take_id == stem) rule.preferred_take = t;
    if (s.mode == SyncOptions::kLtc) {
      const std::int64_t tc = TimecodeToFrames(take.info.timecode.value_or(""), s.fps);
      if (tc < 0) continue;
      for (int c = 0; c < static_cast<int>(s.captures.size()); ++c)
        if (auto a = LtcFrame0(s.captures[c], tc, take.info.duration_s() * s.fps, s.fps))
          result.candidates.push_back({t, c, *a - SecondsTrimmed(take.info)});  // where its capture began, as for pulses
    } else {
      // A take trimmed in the studio is found by its whole capture.
      const auto [from, to] = by_frames.equal_range(take.info.CaptureFrames());
      for (auto it = from; it != to; ++it) result.candidates.push_back({t, it->second, s.captures[it->second].start_s});
    }
  }
  result.match = MatchCaptures(starts, result.candidates, rule, job);
  return result;
}

// Why take `t` is not in this file, in the words of the brief: what was looked for, where, and
// what the file holds there.
std::string NotFoundReason(const FileResult& file, const std::vector<TakeEntry>& takes, const TakeEntry& take,
                           const std::string& name) {
  const Scan& s = file.scan;
  std::string looked_for = s.mode == SyncOptions::kLtc
                               ? "no LTC run holding timecode " + take.info.timecode.value_or("(none)") + " + " +
                                     std::to_string(take.info.frames) + " frames"
                               : "no capture of " + std::to_string(take.info.frames) + " frames";
  std::vector<std::size_t> listed(s.captures.size());
  for (std::size_t c = 0; c < listed.size(); ++c) listed[c] = c;
  // Where the take would be by the matched take nearest to it in tracker time.
  int nearest = -1;
  for (int k : file.match.chosen)
    if (k >= 0 && (nearest < 0 || std::abs(takes[file.candidates[k].take].start_s - take.start_s) <
                                      std::abs(takes[file.candidates[nearest].take].start_s - take.start_s)))
      nearest = k;
  std::string where = " in " + name + " (";
  if (nearest >= 0) {
    const double expected = file.candidates[nearest].audio_s + take.start_s - takes[file.candidates[nearest].take].start_s;
    looked_for += " near " + Seconds(take.start_s) + " s of tracker time";
    std::stable_sort(listed.begin(), listed.end(), [&](std::size_t a, std::size_t b) {
      return std::abs(s.captures[a].start_s - expected) < std::abs(s.captures[b].start_s - expected);
    });
    if (listed.size() > 3) listed.resize(3);
    std::sort(listed.begin(), listed.end());
    where += expected < 0 || expected > s.duration_s
                 ? "it would be at audio " + Seconds(expected) + " s, outside the file's 0–" + Seconds(s.duration_s) + " s"
                 : "expected at audio " + Seconds(expected) + " s";
    where += "; captures there: ";
  } else {
    if (listed.size() > kListed) listed.resize(kListed);
    where += "captures: ";
  }
  for (std::size_t i = 0; i < listed.size(); ++i) where += (i ? ", " : "") + s.captures[listed[i]].what;
  if (nearest < 0 && s.captures.size() > kListed) where += ", …";
  return looked_for + where + ")";
}

std::string AmbiguityReason(const FileResult& file, const std::vector<TakeEntry>& takes, int t, const std::string& name) {
  std::string text = "in " + name + " equally good matches disagree: ";
  std::vector<std::string> others;
  const auto& rivals = file.match.rivals[static_cast<std::size_t>(t)];
  for (std::size_t i = 0; i < rivals.size(); ++i) {
    const int k = rivals[i];
    text += (i ? " or " : "") + (k < 0 ? std::string("no capture") : file.scan.captures[file.candidates[k].capture].text);
    if (k < 0) continue;
    for (std::size_t u = 0; u < takes.size(); ++u)
      for (int r : file.match.rivals[u])
        if (r >= 0 && static_cast<int>(u) != t && file.candidates[r].capture == file.candidates[k].capture &&
            std::find(others.begin(), others.end(), takes[u].info.take_id) == others.end())
          others.push_back(takes[u].info.take_id);
  }
  for (std::size_t i = 0; i < others.size() && i < kListed; ++i) text += (i ? " " : "; the same capture also fits ") + others[i];
  return text + (others.size() > kListed ? " …" : "");
}

// --- Placing files ---------------------------------------------------------------------------

bool SameBytes(const fs::path& a, const fs::path& b) {
  std::error_code error;
  if (fs::equivalent(a, b, error)) return true;
  if (fs::file_size(a) != fs::file_size(b)) return false;
  std::ifstream x(a, std::ios::binary), y(b, std::ios::binary);
  if (!x || !y) throw IoError("cannot compare " + a.string() + " with " + b.string() + ": " + std::strerror(errno));
  std::vector<char> p(1 << 20), q(1 << 20);  // bounded, whatever the file size
  while (x && y) {
    x.read(p.data(), static_cast<std::streamsize>(p.size()));
    y.read(q.data(), static_cast<std::streamsize>(q.size()));
    if (x.gcount() != y.gcount() || !std::equal(p.begin(), p.begin() + x.gcount(), q.begin())) return false;
  }
  return true;
}

// Where a given file lives in the session, and how it gets there (nothing is done here).
void PlanPlacement(const fs::path& session, ImportedFile& file, bool hard_link) {
  const fs::path source = fs::weakly_canonical(fs::absolute(file.source));
  const fs::path inside = source.lexically_relative(fs::weakly_canonical(fs::absolute(session)));
  if (!inside.empty() && *inside.begin() != "..") {
    file.audio_file = inside.generic_string();
    file.placement = "in session";
    return;
  }
  file.audio_file = "audio/" + source.filename().string();
  const fs::path target = session / file.audio_file;
  if (fs::exists(target)) {
    if (!SameBytes(source, target)) {
      file.error = "refusing to import " + file.source.string() + ": " + target.string() + " already exists with different "
                   "bytes; rename one of them (the takes would refer to it by name) or remove the stale one";
      file.placement.clear();
      return;
    }
    file.placement = "already there";
  } else {
    file.placement = hard_link ? "hard link" : "copy";  // Place falls back to a copy where linking fails
  }
}

// Links or copies (temporary file, fsync, then link(2) to the name, which fails rather than
// replace a file that appeared meanwhile: never a half-written or overwritten file there).
void Place(const fs::path& session, ImportedFile& file) {
  if (file.placement != "hard link" && file.placement != "copy") return;
  const fs::path target = session / file.audio_file;
  fs::create_directories(target.parent_path());
  const auto fail = [&](const std::string& reason) {
    throw IoError("cannot " + file.placement + " " + file.source.string() + " to " + target.string() + ": " + reason);
  };
  if (file.placement == "hard link") {
    if (::link(file.source.c_str(), target.c_str()) == 0) return;
    if (errno == EEXIST) fail("it appeared meanwhile; run the import again");
    file.placement = "copy";  // another file system after all, or one without hard links
  }
  const fs::path temp = target.parent_path() / ("." + target.filename().string() + ".importing");
  std::error_code error;
  fs::copy_file(file.source, temp, fs::copy_options::overwrite_existing, error);
  if (error) {
    fs::remove(temp, error);
    fail(error.message());
  }
  const int fd = ::open(temp.c_str(), O_RDONLY);
  bool ok = fd >= 0 && ::fsync(fd) == 0;
  if (fd >= 0) ok = ::close(fd) == 0 && ok;
  ok = ok && ::link(temp.c_str(), target.c_str()) == 0;
  const int saved = errno;
  fs::remove(temp, error);
  if (!ok) fail(saved == EEXIST ? "it appeared meanwhile; run the import again" : std::strerror(saved));
}

}  // namespace

void AudioImportOptions::Check() const {
  CheckOption(channel >= -1, "audio_import", "channel", channel, "must be >= -1 (-1 = session.json sync_channel)");
  CheckOption(max_drift_ppm >= 0 && max_drift_ppm <= 10000, "audio_import", "max_drift_ppm", max_drift_ppm,
              "must be in [0, 10000]");
  CheckOption(tolerance_ms > 0 && tolerance_ms <= 1000, "audio_import", "tolerance_ms", tolerance_ms, "must be in (0, 1000]");
}

const char* ToString(ImportedTake::Result result) {
  static constexpr const char* kNames[] = {"imported", "unchanged", "left alone", "not found", "ambiguous", "refused", "skipped"};
  return kNames[static_cast<int>(result)];
}

int AudioImportReport::Count(ImportedTake::Result result) const {
  return static_cast<int>(std::count_if(takes.begin(), takes.end(), [&](const ImportedTake& t) { return t.result == result; }));
}

bool AudioImportReport::ok() const {
  return Count(ImportedTake::kAmbiguous) == 0 &&
         std::none_of(files.begin(), files.end(), [](const ImportedFile& f) { return !f.error.empty(); });
}

nlohmann::json AudioImportReport::ToJson() const {
  nlohmann::json json{{"dry_run", dry_run}, {"files", nlohmann::json::array()}, {"takes", nlohmann::json::array()}, {"notes", notes}};
  for (const ImportedFile& f : files)
    json["files"].push_back({{"source", f.source.string()}, {"audio_file", f.audio_file}, {"placement", f.placement},
                             {"mode", f.mode == SyncOptions::kAuto ? "" : ToString(f.mode)}, {"duration_s", f.duration_s},
                             {"captures", f.captures}, {"unmatched_captures", f.unmatched_captures}, {"takes", f.takes},
                             {"error", f.error}, {"warnings", f.warnings}});
  for (const ImportedTake& t : takes)
    json["takes"].push_back({{"take", t.take_id}, {"result", ToString(t.result)}, {"audio_file", t.audio_file},
                             {"source", t.source}, {"capture", t.capture}, {"frame0_audio_s", t.frame0_audio_s},
                             {"mode", t.mode}, {"previous_audio_file", t.previous_audio_file}, {"reason", t.reason}});
  return json;
}

AudioImportReport ImportAudio(const fs::path& session_dir, const std::vector<fs::path>& files,
                              const AudioImportOptions& options, const JobControl& job) {
  options.Check();
  const core::SessionInfo session = core::SessionInfo::Load(session_dir / "session.json");
  const int channel = options.channel >= 0 ? options.channel : session.sync_channel;
  if (channel < 0)
    throw OptionsError("session.json of " + session_dir.string() + " has no sync channel (sync_channel = -1): give --channel");
  if (!fs::is_directory(session_dir / "takes")) throw IoError(session_dir.string() + " is not a session folder (no takes/ inside)");

  // Every take, in capture order; those without capture_start_s cannot be placed (nor synced).
  std::vector<TakeEntry> takes;
  for (const auto& entry : fs::directory_iterator(session_dir / "takes")) {
    if (!fs::exists(entry.path() / "take.json")) continue;
    TakeEntry& take = takes.emplace_back();
    take.path = entry.path() / "take.json";
    take.report.take_id = entry.path().filename().string();
    take.report.result = ImportedTake::kSkipped;
    try {
      take.info = core::TakeInfo::Load(take.path);
      // The capture's start: a studio trim moved the take's frame 0 later into it.
      take.start_s = take.info.capture_start_s.value_or(0) - SecondsTrimmed(take.info);
      take.report.previous_audio_file = take.info.audio_file.value_or("");
      take.usable = take.info.capture_start_s && take.info.frames > 0;
      take.report.result = take.usable ? ImportedTake::kNotFound : ImportedTake::kSkipped;
      if (!take.usable) take.report.reason = "take.json has no capture_start_s (its start on the tracker clock), so it cannot be placed in a recording";
    } catch (const Error& error) {
      take.report.reason = error.what();
    }
  }
  std::sort(takes.begin(), takes.end(), [](const TakeEntry& a, const TakeEntry& b) {
    return std::tie(a.start_s, a.report.take_id) < std::tie(b.start_s, b.report.take_id);
  });
  // Pulse spacing and LTC rate from the first take, as the sync stage takes them.
  double marker_rate = 0;
  int fps = 0;
  for (const TakeEntry& take : takes) {
    if (!take.usable) continue;
    if (marker_rate == 0) marker_rate = take.info.rate_hz;
    if (fps == 0 && TimecodeToFrames(take.info.timecode.value_or(""), take.info.timecode_fps.value_or(30)) >= 0)
      fps = take.info.timecode_fps.value_or(30);
  }
  if (marker_rate == 0) marker_rate = session.marker_rate_hz;

  AudioImportReport report;
  report.dry_run = options.dry_run;
  std::vector<FileResult> results(files.size());
  // Per take: (file, candidate) where it was found; files where it was ambiguous.
  std::vector<std::vector<std::pair<std::size_t, int>>> found(takes.size());
  std::vector<std::vector<std::string>> ambiguous(takes.size());
  for (std::size_t f = 0; f < files.size(); ++f) {
    job.ThrowIfCancelled();
    ImportedFile file;
    file.source = files[f];
    const std::string name = files[f].filename().string();
    job.Report("scan " + name + " (" + std::to_string(f + 1) + "/" + std::to_string(files.size()) + ")",
               0.9 * static_cast<double>(f) / static_cast<double>(files.size()));
    try {
      if (!fs::is_regular_file(files[f])) throw IoError(files[f].string() + " not found (or not a file)");
      results[f] = MatchFile(ScanFile(files[f], channel, options.mode, marker_rate, fps), takes, files[f].stem().string(), options, job);
    } catch (const CancelledError&) {
      throw;
    } catch (const Error& error) {
      file.error = error.what();
      report.files.push_back(std::move(file));
      continue;
    }
    const FileResult& r = results[f];
    file.mode = r.scan.mode;
    file.duration_s = r.scan.duration_s;
    std::vector<bool> matched(r.scan.captures.size(), false);
    for (std::size_t t = 0; t < takes.size(); ++t) {
      if (const int k = r.match.chosen[t]; k >= 0) {
        found[t].push_back({f, k});
        matched[static_cast<std::size_t>(r.candidates[k].capture)] = true;
        file.takes.push_back(takes[t].report.take_id);
      } else if (!r.match.rivals[t].empty()) {
        ambiguous[t].push_back(AmbiguityReason(r, takes, static_cast<int>(t), name));
      }
    }
    for (std::size_t c = 0; c < r.scan.captures.size(); ++c) {
      file.captures.push_back(r.scan.captures[c].text);
      if (!matched[c]) file.unmatched_captures.push_back(r.scan.captures[c].text);
    }
    report.files.push_back(std::move(file));
  }

  // Decide per take; plan where a file goes once a take is to come from it.
  job.Report("match", 0.9);
  std::vector<bool> planned(files.size(), false), used(files.size(), false);
  for (std::size_t t = 0; t < takes.size(); ++t) {
    ImportedTake& r = takes[t].report;
    if (!takes[t].usable) continue;
    if (!ambiguous[t].empty() || found[t].size() > 1) {
      r.result = ImportedTake::kAmbiguous;
      if (found[t].size() > 1) r.reason = "found in " + std::to_string(found[t].size()) + " files:";
      for (const auto& [f, k] : found[t])
        if (found[t].size() > 1) r.reason += " " + files[f].string() + " (" + results[f].scan.captures[results[f].candidates[k].capture].text + ")";
      for (std::size_t i = 0; i < ambiguous[t].size() && i < 3; ++i) r.reason += (r.reason.empty() ? "" : "; ") + ambiguous[t][i];
      if (ambiguous[t].size() > 3) r.reason += "; and so in " + std::to_string(ambiguous[t].size() - 3) + " more file(s)";
      if (!ambiguous[t].empty()) r.reason += " (a per-take file named after its take decides; else set audio_file by hand)";
      continue;
    }
    if (found[t].empty()) {
      for (std::size_t f = 0; f < files.size(); ++f)
        if (report.files[f].error.empty())
          r.reason += (r.reason.empty() ? "" : "; ") + NotFoundReason(results[f], takes, takes[t], files[f].filename().string());
      if (r.reason.empty()) r.reason = "no usable file was given";
      continue;
    }
    const auto [f, k] = found[t].front();
    ImportedFile& file = report.files[f];
    if (!planned[f]) PlanPlacement(session_dir, file, options.hard_link), planned[f] = true;
    const MatchCandidate& c = results[f].candidates[k];
    r.source = files[f].string();
    r.capture = c.capture + 1;
    r.frame0_audio_s = c.audio_s + SecondsTrimmed(takes[t].info);
    r.mode = ToString(results[f].scan.mode);
    r.audio_file = file.audio_file;
    if (!file.error.empty()) {
      r.result = ImportedTake::kRefused;
      r.reason = file.error;
    } else if (r.previous_audio_file == file.audio_file) {
      r.result = ImportedTake::kUnchanged;
    } else if (!r.previous_audio_file.empty() && !options.replace) {
      r.result = ImportedTake::kLeftAlone;
      r.reason = "already has audio_file " + r.previous_audio_file + " (give --replace to point it at " + file.audio_file + ")";
    } else {
      r.result = ImportedTake::kImported;
      used[f] = true;
      if (!r.previous_audio_file.empty()) r.reason = "replaces audio_file " + r.previous_audio_file;
    }
  }
  for (std::size_t f = 0; f < files.size(); ++f) {
    if (!report.files[f].error.empty()) continue;
    if (!used[f]) report.files[f].placement.clear();  // nothing to place
  }
  std::vector<std::string> silent;
  for (const TakeEntry& take : takes)
    if (take.usable && take.report.result != ImportedTake::kImported && take.report.previous_audio_file.empty())
      silent.push_back(take.report.take_id);
  if (!silent.empty())
    report.notes.push_back(std::to_string(silent.size()) + " take(s) still have no audio_file (" + silent.front() +
                           (silent.size() > 1 ? ", …" : "") + "): facecap prep's sync stage will fail those takes "
                           "until their recording is imported; the others sync");

  if (!options.dry_run) {
    job.Report("write", 0.95);
    for (ImportedFile& file : report.files)
      if (file.error.empty() && !file.placement.empty()) Place(session_dir, file);
    for (std::size_t t = 0; t < takes.size(); ++t) {
      TakeEntry& take = takes[t];
      const ImportedTake& r = take.report;
      if (r.result != ImportedTake::kImported) continue;
      const std::size_t f = found[t].front().first;
      nlohmann::json details{{"file", r.audio_file},   {"source", fs::absolute(files[f]).lexically_normal().string()},
                             {"capture", r.capture},   {"frame0_audio_s", r.frame0_audio_s},
                             {"mode", r.mode},         {"frames", take.info.frames},
                             {"placement", report.files[f].placement}};
      if (!r.previous_audio_file.empty()) details["replaced"] = r.previous_audio_file;
      take.info.audio_file = r.audio_file;
      take.info.AddHistory(core::Stage::kAudioImport, std::move(details));
      take.info.Save(take.path, /*durable=*/false);  // the file system is synced once below
    }
    io::SyncFileSystem(session_dir);
  }
  for (TakeEntry& take : takes) report.takes.push_back(std::move(take.report));
  job.Report("done", 1.0);
  return report;
}

}  // namespace facecap::prep
