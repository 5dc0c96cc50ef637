// facecap record: record takes from a live source into a session folder through the crash-safe
// recorder; facecap takes / recover: the session catalog and journal recovery.
#include <poll.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <thread>

#include <nlohmann/json.hpp>

#include "acquisition/catalog/catalog.h"
#include "acquisition/catalog/session_folder.h"
#include "acquisition/marker_source.h"
#include "acquisition/recorder/recorder.h"
#include "apps/facecap/cli_common.h"
#include "core/emotion.h"
#include "core/error.h"
#include "core/speech/prompts.h"

namespace facecap::cli {
namespace {

using Clock = std::chrono::steady_clock;

struct RecordArgs {
  std::string source, session, emotion, prompts, sentence;
  int takes = 1;
  double duration = 0;  // 0 = until the tracker stops the capture
  double speed = 0;     // replay:// sources: playback speed (0 = the URL's or real time)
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

void PrintStatus(const acq::MarkerSource& source, std::uint64_t frames, bool terminal) {
  const acq::SourceStatus status = source.status();
  if (!terminal) return;
  std::fprintf(stderr, "\r%-12s %7.1f Hz  %8llu frames  %6llu dropped  latency %6.2f ms   ", acq::ToString(status.state),
               status.rate_hz, static_cast<unsigned long long>(frames),
               static_cast<unsigned long long>(status.frames_dropped), status.latency_ms);
  std::fflush(stderr);
}

// Records one take: frames from now until the capture stops (tracker event, or the frame
// numbers restart with the next capture), the duration is reached, the user presses Enter, or the
// source ends. `got_frames` is false when the source ended before any frame came.
struct TakeOutcome {
  bool got_frames = false;
  bool quit = false, retake = false;
  std::optional<acq::Frame> carry;  // the first frame of the next capture, when one began
};

TakeOutcome RecordOneTake(acq::MarkerSource& source, acq::TakeRecorder& recorder, const RecordArgs& args,
                          double rate_hz, std::optional<acq::Frame> first) {
  TakeOutcome outcome;
  const bool terminal = isatty(STDERR_FILENO) && !args.quiet;
  const auto max_frames = args.duration > 0 ? static_cast<std::uint64_t>(args.duration * rate_hz + 0.5) : 0;
  std::uint64_t frames = 0;
  std::int64_t last_number = -1;
  bool stop_seen = false;
  auto last_frame_at = Clock::now(), last_status = Clock::now();
  auto add = [&](const acq::Frame& frame) {
    recorder.Add(frame);
    last_number = frame.frame_number;
    ++frames;
    last_frame_at = Clock::now();
    outcome.got_frames = true;
  };
  if (first) add(*first);
  while (true) {
    if (max_frames > 0 && frames >= max_frames) break;
    if (auto frame = source.NextFrame(std::chrono::milliseconds(50))) {
      if (last_number >= 0 && static_cast<std::int64_t>(frame->frame_number) <= last_number) {
        outcome.carry = std::move(frame);  // the tracker started the next capture
        break;
      }
      add(*frame);
    }
    for (const auto& event : source.TakeEvents()) {
      if (outcome.got_frames) recorder.AddEvent(event);
      if (event.kind == acq::SourceEvent::Kind::kCaptureStopped && outcome.got_frames) stop_seen = true;
    }
    const auto quiet_for = Clock::now() - last_frame_at;
    if (stop_seen && quiet_for > std::chrono::milliseconds(200)) break;
    const acq::SourceState state = source.status().state;
    if (state == acq::SourceState::kFinished && quiet_for > std::chrono::milliseconds(200)) break;
    if (!outcome.got_frames && quiet_for > std::chrono::seconds(15)) break;  // nothing arrives at all
    if (outcome.got_frames && quiet_for > std::chrono::seconds(10)) break;   // the tracker went away
    if (args.interactive) {
      const char key = PollKey();
      if (key == '\n' || key == 'q' || key == 'r') {
        outcome.quit = key == 'q';
        outcome.retake = key == 'r';
        break;
      }
    }
    if (Clock::now() - last_status > std::chrono::milliseconds(250)) {
      PrintStatus(source, frames, terminal);
      last_status = Clock::now();
    }
  }
  if (terminal) std::fprintf(stderr, "\n");
  return outcome;
}

void RunRecord(const RecordArgs& args) {
  const auto emotion = core::ParseEmotion(args.emotion);
  if (!emotion) throw OptionsError("--emotion \"" + args.emotion + "\" is not one of neutral, happy, sad, surprised, disgusted, afraid, angry");
  if (args.takes < 1) throw OptionsError("--takes " + std::to_string(args.takes) + " must be >= 1");
  if (args.duration < 0) throw OptionsError("--duration must be >= 0");
  PromptCursor prompts(args);
  // A new (or empty) folder becomes a session first, as the studio's New session makes it, so the
  // studio and prep open what this records.
  const std::filesystem::path session_dir(args.session);
  std::error_code ec;
  if (!std::filesystem::exists(session_dir) || std::filesystem::is_empty(session_dir, ec)) {
    acq::CreateSession(session_dir, acq::DefaultSessionInfo(session_dir));
    std::printf("created session %s\n", args.session.c_str());
  }
  // Opening a session finishes whatever an earlier, interrupted recording left as journals.
  for (const auto& take : acq::RecoverSession(args.session).takes)
    std::printf("recovered %s from its journal (%lld frames) before recording\n", take.take_id.c_str(),
                static_cast<long long>(take.frames_received));
  std::string url = args.source;
  if (args.speed > 0) {
    if (url.rfind("replay://", 0) != 0) throw OptionsError("--speed applies to replay:// sources only");
    url += (url.find('?') == std::string::npos ? "?speed=" : "&speed=") + std::to_string(args.speed);
  }
  std::unique_ptr<acq::MarkerSource> source = acq::OpenSource(url);
  source->Start();
  // The stream description is known once the source streams (parameters read).
  const auto deadline = Clock::now() + std::chrono::seconds(15);
  std::optional<acq::Frame> first;
  while (Clock::now() < deadline && !first) {
    first = source->NextFrame(std::chrono::milliseconds(100));
    if (!first && source->status().state == acq::SourceState::kFinished) break;
    if (args.interactive || args.drive) break;
  }
  while (Clock::now() < deadline && source->status().state != acq::SourceState::kStreaming && !first)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const acq::StreamDescription description = source->description();
  if (description.rate_hz <= 0)
    throw Error("no stream from " + args.source + " (" + source->status().message + ")");
  std::printf("recording from %s: %g Hz, %zu markers, %zu analog channels → %s\n", args.source.c_str(),
              description.rate_hz, description.marker_names.size(), description.analog.size(), args.session.c_str());
  acq::TakeRecorder recorder;
  for (int k = 0; k < args.takes; ++k) {
    const core::Prompt& prompt = prompts.current();
    core::TakeInfo info;
    info.sentence_id = prompt.id;
    info.text = prompt.text;
    info.emotion = core::ToString(*emotion);
    info.take_number = core::NextTakeNumber(args.session, prompt.id, info.emotion);
    info.take_id = core::MakeTakeId(prompt.id, info.emotion, info.take_number);
    if (args.interactive) {
      std::printf("\n  [%s]  %s\n  Enter: start and stop, r: retake, q: quit\n", info.emotion.c_str(), prompt.text.c_str());
      std::fflush(stdout);
      char key = 0;
      while ((key = PollKey()) == 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (key == 'q') break;
      while (source->NextFrame(std::chrono::milliseconds(0))) {
      }  // start from now, not from what queued while waiting
      first.reset();
    }
    if (args.drive && !source->StartCapture())
      throw Error("the tracker at " + args.source + " refused Start (is another client master?)");
    recorder.Begin(args.session, info, description);
    TakeOutcome outcome = RecordOneTake(*source, recorder, args, description.rate_hz, std::move(first));
    first = std::move(outcome.carry);
    if (args.drive) source->StopCapture();
    const acq::TakeSummary summary = recorder.Finish();
    std::printf("take %s: %lld frames (%lld dropped), %.2f s\n", summary.take_id.c_str(),
                static_cast<long long>(summary.rows), static_cast<long long>(summary.dropped_frames), summary.duration_s);
    std::fflush(stdout);
    if (outcome.retake) {
      acq::Catalog::Open(args.session).SetStatus(summary.take_id, "rejected");
      --k;
      continue;
    }
    prompts.Advance();
    if (outcome.quit || !outcome.got_frames) break;
  }
  source->Stop();
  const acq::RecorderStats stats = recorder.stats();
  std::printf("receive → journal latency: p50 %.3f ms, p99 %.3f ms, max %.3f ms over the last take\n", stats.p50_ms,
              stats.p99_ms, stats.max_ms);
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
  record->callback([args] { RunRecord(*args); });

  auto* takes = app.add_subcommand("takes", "List the takes of a session from its catalog");
  auto session = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  takes->add_option("SESSION", *session, "Session folder")->required()->check(CLI::ExistingDirectory);
  takes->add_flag("--json", *json, "Print JSON");
  takes->callback([session, json] {
    acq::Catalog catalog = acq::Catalog::Open(*session);
    catalog.Rebuild();  // picks up takes written without a catalog (e.g. by the simulator)
    nlohmann::json list = nlohmann::json::array();
    for (const auto& row : catalog.Takes())
      list.push_back({{"id", row.id}, {"sentence_id", row.sentence_id}, {"emotion", row.emotion},
                      {"take_number", row.take_number}, {"duration_s", row.duration_s}, {"frames", row.frames},
                      {"dropped_frames", row.dropped_frames}, {"status", row.status}, {"notes", row.notes},
                      {"recovered", row.recovered}, {"prompt_text", row.prompt_text}});
    if (*json) return PrintJson(list);
    std::printf("%-24s %-10s %8s %8s %8s  %s\n", "take", "emotion", "frames", "dropped", "seconds", "status");
    for (const auto& row : list)
      std::printf("%-24s %-10s %8lld %8lld %8.2f  %s\n", row["id"].get<std::string>().c_str(),
                  row["emotion"].get<std::string>().c_str(), row["frames"].get<long long>(),
                  row["dropped_frames"].get<long long>(), row["duration_s"].get<double>(),
                  row["status"].get<std::string>().c_str());
  });

  auto* recover = app.add_subcommand("recover", "Rebuild takes whose recording was interrupted from their journals");
  auto recover_session = std::make_shared<std::string>();
  recover->add_option("SESSION", *recover_session, "Session folder")->required()->check(CLI::ExistingDirectory);
  recover->callback([recover_session] {
    const acq::RecoverySummary summary = acq::RecoverSession(*recover_session);
    for (const auto& take : summary.takes)
      std::printf("recovered %s: %lld frames%s\n", take.take_id.c_str(), static_cast<long long>(take.frames_received),
                  take.journal_stop_reason.empty() ? "" : (" (" + take.journal_stop_reason + ")").c_str());
    for (const auto& failure : summary.failures) std::printf("could not recover %s\n", failure.c_str());
    std::printf("%zu take(s) recovered, %d already complete, %zu failed\n", summary.takes.size(), summary.already_final,
                summary.failures.size());
    if (!summary.failures.empty()) throw Error("some takes could not be recovered");
  });
}

}  // namespace facecap::cli
