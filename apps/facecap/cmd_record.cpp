// facecap record: record takes from a live source into a session folder through the crash-safe
// recorder; facecap takes / recover: the session catalog and journal recovery.
#include <poll.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <thread>

#include <nlohmann/json.hpp>

#include "acquisition/catalog/catalog.h"
#include "acquisition/catalog/session_folder.h"
#include "acquisition/marker_source.h"
#include "acquisition/recorder/recorder.h"
#include "acquisition/recorder/recording_session.h"
#include "acquisition/replay/replay_source.h"
#include "apps/facecap/cli_common.h"
#include "core/emotion.h"
#include "core/error.h"
#include "core/options.h"
#include "core/session.h"
#include "core/speech/prompts.h"
#include "core/take_info.h"

namespace facecap::cli {
namespace {

struct RecordArgs {
  std::string source, session, emotion, prompts, sentence;
  std::string audio, audio_server;
  int audio_channels = 0;  // 0 = what session.json's speech and sync channels need
  int takes = 1;
  double duration = 0;  // 0 = until the tracker stops the capture
  double speed = 0;     // replay:// sources: playback speed (0 = the URL's or real time)
  std::int64_t max_gap_frames = 0;  // 0 = RecorderOptions' default (ten seconds of frames)
  bool interactive = false, drive = false, quiet = false;
};

// What the actor reads next: the prompt list in order from --sentence (or the first).
class PromptCursor {
 public:
  explicit PromptCursor(const RecordArgs& args) {
    if (!args.prompts.empty()) prompts_ = core::LoadPrompts(args.prompts);
    if (!args.sentence.empty()) {
      for (std::size_t i = 0; i < prompts_.size(); ++i)
        if (prompts_[i].id == args.sentence) next_ = i;
      if (prompts_.empty()) prompts_.push_back({args.sentence, ""});
      else if (prompts_[next_].id != args.sentence)
        throw OptionsError("--sentence " + args.sentence + " is not in " + args.prompts);
    }
    if (prompts_.empty()) prompts_.push_back({"take", ""});
  }
  const core::Prompt& current() const { return prompts_[next_ % prompts_.size()]; }
  void Advance() { ++next_; }

 private:
  std::vector<core::Prompt> prompts_;
  std::size_t next_ = 0;
};

// A key the user pressed in interactive mode ('\n' for Enter), or 0.
char PollKey() {
  pollfd p{STDIN_FILENO, POLLIN, 0};
  if (::poll(&p, 1, 0) <= 0) return 0;
  char line[64];
  const ssize_t n = ::read(STDIN_FILENO, line, sizeof(line));
  return n > 0 ? line[0] : 'q';
}

void PrintStatus(const acq::RecordingStatus& status, double audio_rate_hz) {
  std::fprintf(stderr, "\r%-12s %7.1f Hz  %8llu frames  %6llu dropped  latency %6.2f ms", acq::ToString(status.markers.state),
               status.markers.rate_hz, static_cast<unsigned long long>(status.take_frames),
               static_cast<unsigned long long>(status.markers.frames_dropped), status.markers.latency_ms);
  if (status.audio)
    std::fprintf(stderr, "  audio %s %.1f s", acq::ToString(status.audio->state),
                 static_cast<double>(status.take_audio_samples) / audio_rate_hz);
  std::fprintf(stderr, "   ");
  std::fflush(stderr);
}

acq::RecordingOptions MakeOptions(const RecordArgs& args, const core::SessionInfo& session) {
  acq::RecordingOptions options;
  options.source_url = args.source;
  if (args.speed > 0) {
    if (options.source_url.rfind("replay://", 0) != 0) throw OptionsError("--speed applies to replay:// sources only");
    options.source_url += (options.source_url.find('?') == std::string::npos ? "?speed=" : "&speed=") + std::to_string(args.speed);
  }
  options.recorder.max_gap_frames = args.max_gap_frames;
  options.audio_url = args.audio;
  options.audio.server = args.audio_server;
  options.audio.rate_hz = static_cast<int>(std::lround(session.audio_rate_hz));
  // Every channel session.json names (speech, sync) must exist in what is recorded.
  options.audio.channels =
      args.audio_channels > 0 ? args.audio_channels : std::max(2, std::max(session.speech_channel, session.sync_channel) + 1);
  return options;
}

// `facecap takes`: the catalog, refreshed from the take.json files first; on a session that cannot
// be written (read-only media, another user's folder) the take.json files are listed as they are,
// with status and notes from the catalog where it can be read. A take whose take.json cannot be
// read is listed as "unreadable" with the reason, never left out.
void ListTakes(const std::filesystem::path& session_dir, bool as_json) {
  std::vector<acq::TakeRow> rows;
  std::vector<acq::UnreadableTake> unreadable;
  try {
    acq::Catalog catalog = acq::Catalog::Open(session_dir);
    unreadable = catalog.Rebuild().unreadable;  // picks up takes written without a catalog (e.g. simulated)
    rows = catalog.Takes();
  } catch (const IoError& error) {
    std::fprintf(stderr, "facecap: note: the catalog cannot be updated (%s); listing the take.json files read-only\n",
                 error.what());
    acq::TakeFileScan scan = acq::ScanTakeFiles(session_dir);
    const std::optional<acq::Catalog> catalog = acq::Catalog::OpenReadOnly(session_dir);
    for (acq::TakeRow& row : scan.rows)
      if (const auto stored = catalog ? catalog->FindTake(row.id) : std::nullopt) {
        row.status = stored->status;
        row.notes = stored->notes;
      }
    rows = std::move(scan.rows);
    unreadable = std::move(scan.unreadable);
  }
  nlohmann::json list = nlohmann::json::array();
  for (const auto& row : rows)
    list.push_back({{"id", row.id}, {"sentence_id", row.sentence_id}, {"emotion", row.emotion},
                    {"take_number", row.take_number}, {"duration_s", row.duration_s}, {"frames", row.frames},
                    {"dropped_frames", row.dropped_frames}, {"status", row.status}, {"notes", row.notes},
                    {"recovered", row.recovered}, {"prompt_text", row.prompt_text}});
  for (const auto& bad : unreadable) list.push_back({{"id", bad.id}, {"status", "unreadable"}, {"error", bad.error}});
  std::sort(list.begin(), list.end(), [](const auto& a, const auto& b) { return a["id"] < b["id"]; });
  if (as_json) return PrintJson(list);
  std::printf("%-24s %-10s %8s %8s %8s  %s\n", "take", "emotion", "frames", "dropped", "seconds", "status");
  for (const auto& row : list) {
    if (row["status"] == "unreadable") {
      std::printf("%-24s %-10s %8s %8s %8s  unreadable: %s\n", row["id"].get<std::string>().c_str(), "?", "-", "-", "-",
                  row["error"].get<std::string>().c_str());
      continue;
    }
    std::printf("%-24s %-10s %8lld %8lld %8.2f  %s\n", row["id"].get<std::string>().c_str(),
                row["emotion"].get<std::string>().c_str(), row["frames"].get<long long>(),
                row["dropped_frames"].get<long long>(), row["duration_s"].get<double>(),
                row["status"].get<std::string>().c_str());
  }
}

// Everything about the sources that can be known without them, before anything touches the disk:
// a bad URL must not leave a new session folder behind.
void CheckSources(const RecordArgs& args) {
  const acq::RecordingOptions options = MakeOptions(args, acq::DefaultSessionInfo(args.session));
  options.Check();
  acq::CheckSourceUrl(options.source_url);
  if (options.source_url.rfind("replay://", 0) == 0) {
    const std::filesystem::path file = acq::ParseReplayUrl(options.source_url).file;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
      throw OptionsError("--source " + args.source + ": " + file.string() + " is not a file");
  }
  if (!args.audio.empty()) acq::ParsePulseUrl(args.audio, "source");
}

void RunRecord(const RecordArgs& args) {
  const auto emotion = core::ParseEmotion(args.emotion);
  if (!emotion) throw OptionsError("--emotion \"" + args.emotion + "\" is not one of neutral, happy, sad, surprised, disgusted, afraid, angry");
  if (args.takes < 1) throw OptionsError("--takes " + std::to_string(args.takes) + " must be >= 1");
  if (!(args.duration >= 0 && args.duration <= 86400))  // also NaN
    throw OptionsError("--duration " + DescribeValue(args.duration) + " must be between 0 and 86400 s (a day)");
  if (args.audio_channels < 0) throw OptionsError("--audio-channels must be >= 1");
  if (args.max_gap_frames < 0) throw OptionsError("--max-gap-frames must be >= 0 (0 = ten seconds of frames)");
  PromptCursor prompts(args);
  CheckSources(args);
  // A new (or empty) folder becomes a session first, as the studio's New session makes it, so the
  // studio and prep open what this records.
  const std::filesystem::path session_dir(args.session);
  std::error_code ec;
  if (!std::filesystem::exists(session_dir) || std::filesystem::is_empty(session_dir, ec)) {
    acq::CreateSession(session_dir, acq::DefaultSessionInfo(session_dir));
    std::printf("created session %s\n", args.session.c_str());
  }
  const core::SessionInfo session = core::SessionInfo::Load(session_dir / "session.json");
  // Opening a session finishes whatever an earlier, interrupted recording left as journals.
  const acq::RecoverySummary recovered = acq::RecoverSession(args.session);
  for (const auto& take : recovered.takes)
    std::printf("recovered %s from its journal (%lld frames) before recording\n", take.take_id.c_str(),
                static_cast<long long>(take.frames_received));
  // Neither stops this recording: they concern earlier takes, and `facecap recover` retries failures.
  for (const auto& aside : recovered.set_aside) std::fprintf(stderr, "facecap: warning: set aside %s\n", aside.c_str());
  for (const auto& failure : recovered.failures)
    std::fprintf(stderr, "facecap: warning: could not recover %s\n", failure.c_str());

  acq::RecordingWaiter waiter;
  acq::RecordingSession recording(session_dir, MakeOptions(args, session), waiter.Callbacks());
  recording.Start();
  if (!waiter.WaitForStream(std::chrono::seconds(15))) {
    const acq::RecordingStatus status = waiter.status();
    if (!status.source_error.empty()) throw Error("cannot record from " + args.source + ": " + status.source_error);
    throw Error("no stream from " + args.source + " within 15 s (" + status.markers.message + ")");
  }
  const acq::StreamDescription description = recording.description();
  std::printf("recording from %s: %g Hz, %zu markers, %zu analog channels%s → %s\n", args.source.c_str(),
              description.rate_hz, description.marker_names.size(), description.analog.size(),
              args.audio.empty() ? "" : (", audio from " + args.audio).c_str(), args.session.c_str());
  const bool terminal = isatty(STDERR_FILENO) && !args.quiet;
  acq::RecorderStats stats;
  int failures = 0;
  for (int k = 0; k < args.takes; ++k) {
    const core::Prompt& prompt = prompts.current();
    acq::TakeRequest request;
    request.info.sentence_id = prompt.id;
    request.info.text = prompt.text;
    request.info.emotion = core::ToString(*emotion);
    request.info.take_number = core::NextTakeNumber(args.session, prompt.id, request.info.emotion);
    request.info.take_id = core::MakeTakeId(prompt.id, request.info.emotion, request.info.take_number);
    request.drive_capture = args.drive;
    request.max_frames = args.duration > 0 ? static_cast<std::int64_t>(args.duration * description.rate_hz + 0.5) : 0;
    request.begin_with_capture = !args.interactive && !args.drive;
    request.end_with_capture = true;
    if (args.interactive) {
      std::printf("\n  [%s]  %s\n  Enter: start and stop, r: retake, q: quit\n", request.info.emotion.c_str(), prompt.text.c_str());
      std::fflush(stdout);
      char key = 0;
      while ((key = PollKey()) == 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (key == 'q') break;
    }
    waiter.ExpectTake();
    recording.StartTake(request);
    bool quit = false, retake = false;
    acq::RecordingWaiter::Outcome outcome;
    while (!(outcome = waiter.WaitForTake(recording, std::chrono::milliseconds(100))).done) {
      if (terminal) PrintStatus(waiter.status(), session.audio_rate_hz);
      if (args.interactive) {
        const char key = PollKey();
        if (key == '\n' || key == 'q' || key == 'r') {
          quit = key == 'q';
          retake = key == 'r';
          recording.StopTake();
        }
      }
    }
    const std::optional<acq::TakeSummary>& summary = outcome.finished;
    const std::vector<std::string>& errors = outcome.errors;
    if (terminal) std::fprintf(stderr, "\n");
    for (const auto& error : errors) std::fprintf(stderr, "facecap: %s\n", error.c_str());
    if (!summary) {
      // A take that could not begin (the tracker refused, the take exists) records nothing.
      ++failures;
      break;
    }
    stats = summary->stats;
    std::printf("take %s: %lld frames (%lld dropped), %.2f s", summary->take_id.c_str(),
                static_cast<long long>(summary->rows), static_cast<long long>(summary->dropped_frames),
                summary->duration_s);
    if (summary->audio_samples > 0)
      std::printf(", audio %.2f s (frame 0 at %.3f s by the host clock)",
                  static_cast<double>(summary->audio_samples) / session.audio_rate_hz,
                  summary->audio_offset_estimate_s.value_or(0.0));
    std::printf("\n");
    for (const auto& warning : summary->warnings) std::printf("  warning: %s\n", warning.c_str());
    std::fflush(stdout);
    if (retake) {
      acq::Catalog::Open(args.session).SetStatus(summary->take_id, "rejected");
      --k;
      continue;
    }
    prompts.Advance();
    if (quit || summary->rows == 0) break;
  }
  recording.Stop();
  std::printf("receive → journal latency: p50 %.3f ms, p99 %.3f ms, max %.3f ms over the last take\n", stats.p50_ms,
              stats.p99_ms, stats.max_ms);
  if (failures > 0) throw Error("recording stopped: a take could not be recorded (see above)");
}

}  // namespace

void AddRecordCommands(CLI::App& app) {
  auto* record = app.add_subcommand("record", "Record takes from a live source into a session (crash-safe)");
  auto args = std::make_shared<RecordArgs>();
  record->add_option("--source", args->source, "qtm://HOST[:PORT], replay://FILE[?speed=X] or usb://VID:PID")->required();
  record->add_option("--session", args->session, "Session folder")->required();
  record->add_option("--emotion", args->emotion, "Emotion of these takes")->required();
  record->add_option("--prompts", args->prompts, "Prompt list (id<TAB>text); takes follow it in order");
  record->add_option("--sentence", args->sentence, "Start at this sentence id");
  record->add_option("--takes", args->takes, "Number of takes")->capture_default_str();
  record->add_option("--duration", args->duration, "Seconds per take (0 = until the tracker stops the capture)");
  record->add_flag("--interactive", args->interactive, "Show each prompt; Enter starts and stops, r retakes, q quits");
  record->add_option("--speed", args->speed, "replay:// only: play the file X times real time");
  record->add_flag("--drive", args->drive, "Drive the tracker's captures (QTM TakeControl/Start/Stop)");
  record->add_flag("--quiet", args->quiet, "No live status line");
  record->add_option("--max-gap-frames", args->max_gap_frames,
                     "Longest run of skipped frame numbers recorded as missing rows; a larger jump is not believed "
                     "and the frames after it are renumbered to follow on (0 = ten seconds of frames)");
  record->add_option("--audio", args->audio,
                     "Record audio beside the markers from this input (pulse://SOURCE; `facecap devices` lists them)");
  record->add_option("--audio-server", args->audio_server, "PulseAudio server of --audio (default: the user's)");
  record->add_option("--audio-channels", args->audio_channels,
                     "Audio channels to record (default: enough for session.json's speech and sync channels, at least 2)");
  record->callback([args] { RunRecord(*args); });

  auto* takes = app.add_subcommand("takes", "List the takes of a session from its catalog");
  auto session = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  takes->add_option("SESSION", *session, "Session folder")->required()->check(CLI::ExistingDirectory);
  takes->add_flag("--json", *json, "Print JSON");
  takes->callback([session, json] { ListTakes(*session, *json); });

  auto* recover = app.add_subcommand("recover", "Rebuild takes whose recording was interrupted from their journals");
  auto recover_session = std::make_shared<std::string>();
  recover->add_option("SESSION", *recover_session, "Session folder")->required()->check(CLI::ExistingDirectory);
  recover->callback([recover_session] {
    const acq::RecoverySummary summary = acq::RecoverSession(*recover_session);
    for (const auto& take : summary.takes)
      std::printf("recovered %s: %lld frames%s\n", take.take_id.c_str(), static_cast<long long>(take.frames_received),
                  take.journal_stop_reason.empty() ? "" : (" (" + take.journal_stop_reason + ")").c_str());
    for (const auto& failure : summary.failures) std::printf("could not recover %s\n", failure.c_str());
    for (const auto& aside : summary.set_aside) std::printf("set aside %s\n", aside.c_str());
    std::printf("%zu take(s) recovered, %d already complete, %zu failed, %zu set aside\n", summary.takes.size(),
                summary.already_final, summary.failures.size(), summary.set_aside.size());
    // A set-aside journal is reported (and fails this run) once; the next recovery no longer meets it.
    if (!summary.failures.empty() || !summary.set_aside.empty()) throw Error("some takes could not be recovered");
  });
}

}  // namespace facecap::cli
