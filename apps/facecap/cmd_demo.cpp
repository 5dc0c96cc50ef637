// facecap demo [--out DIR]: the main job on the built-in simulated session, the whole chain:
// (1) simulate a recording session into DIR/session, (2) stream three happy takes through the
// emulated QTM tracker into a recorded session DIR/recorded, checking the recording against what
// was served, (3) prep the recorded session into a corpus, (4) write one take — markers, labels,
// audio and FAPs — in every supported format into DIR/formats, read each file back and print its
// `info`, then (demo_training.cpp) (5) prep the simulated session, (6) train one model per
// emotion, (7) synthesise a new Swedish sentence in every emotion, (8) evaluate with a report and
// (9) render the syntheses on the talking head: a video per emotion and a contact sheet.
#include <cmath>
#include <cstdio>
#include <functional>

#include "apps/facecap/cli_common.h"
#include "apps/facecap/demo_data.h"
#include "apps/facecap/demo_stream.h"
#include "apps/facecap/demo_training.h"
#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/c3d.h"
#include "core/io/fap_file.h"
#include "core/io/file_util.h"
#include "core/io/output_paths.h"
#include "core/io/registry.h"
#include "core/io/textgrid.h"
#include "prep/pipeline.h"
#include "sim/simulator.h"
#include "workflows/prep_workflow.h"

namespace facecap::cli {
namespace {

// Largest coordinate difference over samples present in both; -1 when the missing patterns differ
// (a format that loses or invents samples fails the demo).
double MaxPositionError(const core::Take& a, const core::Take& b) {
  if (a.frame_count() != b.frame_count() || a.marker_names != b.marker_names) return -1;
  double worst = 0;
  for (std::int64_t f = 0; f < a.frame_count(); ++f)
    for (int m = 0; m < a.marker_count(); ++m) {
      if (a.IsPresent(f, m) != b.IsPresent(f, m)) return -1;
      if (a.IsPresent(f, m)) worst = std::max<double>(worst, (a.Position(f, m) - b.Position(f, m)).cwiseAbs().maxCoeff());
    }
  return worst;
}

// Largest time difference over the interval boundaries of tiers both annotations have.
double MaxBoundaryError(const core::Annotation& written, const core::Annotation& read) {
  double worst = 0;
  for (const auto& tier : written.tiers) {
    const core::LabelTier* other = read.FindTier(tier.name);
    if (!other) continue;
    std::vector<core::Interval> labelled, other_labelled;
    for (const auto& i : tier.intervals) if (!i.label.empty()) labelled.push_back(i);
    for (const auto& i : other->intervals) if (!i.label.empty()) other_labelled.push_back(i);
    if (labelled.size() != other_labelled.size()) return -1;
    for (std::size_t k = 0; k < labelled.size(); ++k) {
      if (labelled[k].label != other_labelled[k].label) return -1;
      worst = std::max({worst, std::abs(labelled[k].start_s - other_labelled[k].start_s),
                        std::abs(labelled[k].end_s - other_labelled[k].end_s)});
    }
  }
  return worst;
}

std::string OneLineSummary(const nlohmann::json& info) {
  char line[160];
  const std::string kind = info["kind"];
  if (kind == "markers")
    std::snprintf(line, sizeof line, "%d frames x %d markers @ %g Hz, %d analog", info["frames"].get<int>(),
                  info["markers"].get<int>(), info["rate_hz"].get<double>(), info["analog_channels"].get<int>());
  else if (kind == "labels")
    std::snprintf(line, sizeof line, "%zu tiers, %.2f s", info["tiers"].size(), info["end_s"].get<double>());
  else if (kind == "audio")
    std::snprintf(line, sizeof line, "%d channels @ %g Hz, %.2f s", info["channels"].get<int>(),
                  info["rate_hz"].get<double>(), info["seconds"].get<double>());
  else
    std::snprintf(line, sizeof line, "%d frames @ %g fps, %zu FAPs", info["frames"].get<int>(),
                  info["rate_hz"].get<double>(), info["faps_sent"].size());
  return line;
}

struct Output {
  std::string file;
  std::function<void(const std::filesystem::path&)> write;
  std::function<double(const std::filesystem::path&)> check;  // max error; < 0 = mismatch
  double tolerance;
  const char* unit;
};

// The demo's folder is its own scratch space: new, empty, or an earlier demo's (it carries this
// file), whose contents the demo replaces without asking. Any other folder is refused.
constexpr const char* kDemoMarker = ".facecap-demo";

void ClaimDemoFolder(const std::filesystem::path& demo_dir) {
  const bool earlier_demo = std::filesystem::is_regular_file(demo_dir / kDemoMarker);
  std::error_code ec;
  if (!earlier_demo && std::filesystem::is_directory(demo_dir, ec) && !std::filesystem::is_empty(demo_dir, ec))
    throw OptionsError("demo --out " + demo_dir.string() +
                       ": is not empty and not an earlier demo's folder; the demo replaces only its own output — "
                       "choose a new or empty folder");
  io::CheckOutputFolder(demo_dir, {"--out", {}, earlier_demo});  // not a file, not inside a session's data
  std::filesystem::create_directories(demo_dir);
  io::WriteFileAtomically(demo_dir / kDemoMarker, "written by `facecap demo`, which replaces this folder's contents\n");
}

int RunDemo(const std::filesystem::path& demo_dir, int sentences, sim::ActorModel actor) {
  ClaimDemoFolder(demo_dir);
  // 1. Simulate.
  sim::SimulationOptions options;
  options.out_dir = demo_dir / "session";
  options.sentences = sentences;
  options.actor_model = actor;
  options.unlabelled = true;
  options.replace = true;  // the demo's own folder (ClaimDemoFolder)
  std::printf("1. simulate: the %s actor, %d sentences × 7 emotions, 60 Hz markers, 48 kHz session audio → %s\n",
              sim::ToString(actor), sentences, options.out_dir.c_str());
  JobControl job;
  job.progress = ProgressPrinter("   simulate");
  const sim::SimulationSummary summary = sim::Simulate(options, job);
  EndProgressLine();
  std::printf("   %d takes, %lld frames (%.1f s of capture), %d occlusion gaps, %d dropped frames, %.1f s of audio\n\n",
              summary.takes, static_cast<long long>(summary.frames), summary.capture_seconds, summary.gaps,
              summary.dropped_frames, summary.audio_seconds);

  // 2. Stream through the emulated tracker and record markers and audio, as a lab would.
  const std::filesystem::path recorded = demo_dir / "recorded";
  std::printf("2. capture day: 3 happy takes through an emulated QTM tracker (QTM RT over TCP, real time) with its audio "
              "through PulseAudio, recorded into %s\n",
              recorded.c_str());
  const StreamResult streamed = StreamAndRecord(options.out_dir, recorded, "happy", 3);
  std::printf("   %d takes, %lld frames, %lld dropped, %.1f s of audio; receive → journal p99 latency %.3f ms; catalog "
              "%s\n\n",
              streamed.takes, streamed.frames, streamed.dropped, streamed.audio_seconds, streamed.p99_latency_ms,
              (recorded / "catalog.sqlite").c_str());

  // 3. Prep: the recorded takes (markers, their own audio recordings with the sync channel, the
  // sentences' transcription standing in for the aligner) through every stage to a corpus, and
  // the catalog after it — the workflow `facecap prep` runs.
  std::printf("3. prep the recorded session: head frame, gaps, filter, audio sync, labels, visemes, FAPs → %s\n",
              (recorded / "corpus.h5").c_str());
  JobControl prep_job;
  prep_job.progress = ProgressPrinter("   prep");
  prep::PrepOptions prep_options;
  prep_options.export_split.test_sentences_per_emotion = 1;  // three sentences: two to train, one to test
  prep_options.labels.use_truth_transcription = true;
  const prep::PrepReport prepared = workflows::RunPrepWorkflow(recorded, prep_options, prep_job).prep;
  EndProgressLine();
  int prepared_ok = 0;
  double worst_head = 0, filled = 0, worst_sync_ms = 0;
  for (const auto& take : prepared.takes) {
    prepared_ok += take.ok ? 1 : 0;
    worst_head = std::max(worst_head, take.head_residual_mm);
    filled += take.filled_fraction / static_cast<double>(prepared.takes.size());
    worst_sync_ms = std::max(worst_sync_ms, take.sync_jitter_ms);
    if (!take.ok) std::printf("   %s: %s: %s\n", take.id.c_str(), take.failed_stage.c_str(), take.error.c_str());
    else if (take.stages.contains("sync"))
      std::printf("   %-20s found in its recording at %.4f s by the sync pulses\n", take.id.c_str(),
                  take.stages["sync"].value("offset_s", 0.0));
  }
  std::printf("   %d of %zu takes prepared in %.2f s (median head-fit residual ≤ %.3f mm, %.2f %% of samples "
              "gap-filled, sync jitter ≤ %.4f ms)\n\n",
              prepared_ok, prepared.takes.size(), prepared.seconds, worst_head, 100 * filled, worst_sync_ms);

  // 4. Every format.
  const std::filesystem::path out_dir = demo_dir / "formats";
  std::filesystem::create_directories(out_dir);
  const DemoRecording demo = LoadDemoRecording(options.out_dir, "s001-happy-1");
  std::printf("4. formats: take %s (%.1f s, %d markers, sync as a %g Hz analog channel), its phones, audio and FAPs "
              "→ %s/\n",
              demo.take_id.c_str(), demo.take.duration_s(), demo.take.marker_count(), demo.take.analog[0].rate_hz,
              out_dir.c_str());
  auto take_check = [&](const std::filesystem::path& p) { return MaxPositionError(demo.take, io::ReadTake(p)); };
  auto labels_check = [&](const std::filesystem::path& p) {
    return MaxBoundaryError(demo.labels, io::ReadAnnotation(p));
  };
  auto textgrid = [&](io::TextGridStyle style) {
    return [&, style](const std::filesystem::path& p) { io::WriteTextGrid(demo.labels, p, style); };
  };
  io::C3dWriteOptions int16;
  int16.storage = io::C3dWriteOptions::Storage::kInt16;
  const std::vector<Output> outputs = {
      {"take.c3d", [&](const auto& p) { io::WriteC3d(demo.take, p); }, take_check, 0.0, "mm"},
      {"take_int16.c3d", [&](const auto& p) { io::WriteC3d(demo.take, p, int16); }, take_check, 0.1, "mm"},
      {"take.trc", [&](const auto& p) { io::WriteTake(demo.take, p); }, take_check, 1e-3, "mm"},
      {"take.tsv", [&](const auto& p) { io::WriteTake(demo.take, p); }, take_check, 1e-3, "mm"},
      {"labels.TextGrid", textgrid(io::TextGridStyle::kLong), labels_check, 1e-9, "s"},
      {"labels_short.TextGrid", textgrid(io::TextGridStyle::kShort), labels_check, 1e-9, "s"},
      {"labels_chrono.TextGrid", textgrid(io::TextGridStyle::kChronological), labels_check, 1e-9, "s"},
      {"labels.json", [&](const auto& p) { io::WriteAnnotation(demo.labels, p); }, labels_check, 1e-9, "s"},
      {"phones.lab", [&](const auto& p) { io::WriteAnnotation(demo.labels, p); }, labels_check, 1e-7, "s"},
      {"labels.par", [&](const auto& p) { io::WriteAnnotation(demo.labels, p); }, labels_check, 1.0 / 16000, "s"},
      {"audio.wav", [&](const auto& p) { io::WriteAudio(demo.audio, p); },
       [&](const auto& p) { return (io::ReadAudio(p).samples - demo.audio.samples).cwiseAbs().maxCoeff() * 1.0; },
       1.0 / 32768, "full scale"},
      {"audio.flac", [&](const auto& p) { io::WriteAudio(demo.audio, p); },
       [&](const auto& p) { return (io::ReadAudio(p).samples - demo.audio.samples).cwiseAbs().maxCoeff() * 1.0; },
       1.0 / 32768, "full scale"},
      {"faps.fap", [&](const auto& p) { io::WriteFap(demo.faps, p); },
       [&](const auto& p) { return (io::ReadFap(p).values - demo.faps.values).cwiseAbs().maxCoeff(); }, 0.0, "FAPU"},
  };
  int failures = 0;
  for (const auto& output : outputs) {
    const std::filesystem::path path = out_dir / output.file;
    output.write(path);
    const double error = output.check(path);
    const bool ok = error >= 0 && error <= output.tolerance;
    failures += ok ? 0 : 1;
    const nlohmann::json info = DescribeFile(path);
    const std::string line = OneLineSummary(info);
    std::printf("%-24s %-12s %-40s  read back: %s (max error %g %s)\n", output.file.c_str(),
                info["format"].get<std::string>().c_str(), line.c_str(), ok ? "ok" : "MISMATCH", error, output.unit);
  }
  std::printf("\n`facecap info %s/take.c3d`:\n%s", out_dir.c_str(),
              FormatDescription(DescribeFile(out_dir / "take.c3d")).c_str());
  if (prepared_ok != static_cast<int>(prepared.takes.size())) {
    std::fprintf(stderr, "facecap demo: %zu take(s) failed prep\n", prepared.takes.size() - prepared_ok);
    return 1;
  }
  if (streamed.takes_with_audio != streamed.takes) {
    std::fprintf(stderr, "facecap demo: %d of %d recorded take(s) have no audio\n", streamed.takes - streamed.takes_with_audio,
                 streamed.takes);
    return 1;
  }
  if (streamed.mismatched_takes) {
    std::fprintf(stderr, "facecap demo: %d recorded take(s) differ from what the tracker served\n", streamed.mismatched_takes);
    return 1;
  }
  if (failures) {
    std::fprintf(stderr, "facecap demo: %d file(s) did not read back as written\n", failures);
    return 1;
  }
  std::printf("\nall %zu files written and read back within their format's precision\n\n", outputs.size());
  return RunTrainingDemo(demo_dir, options.out_dir, 5);
}

}  // namespace

void AddDemoCommand(CLI::App& app) {
  auto* command = app.add_subcommand("demo", "Run the demo: simulate, stream and record, prep, every format, train, synthesise, evaluate");
  auto out = std::make_shared<std::string>("demo");
  auto sentences = std::make_shared<int>(20);
  // The realistic actor by default: on the simple one every emotion is a held posture, so the
  // demo's recognisability and variance figures would be built in, not earned (issue 18).
  auto actor = std::make_shared<std::string>("realistic");
  command->add_option("--out", *out, "Output folder: new, empty, or an earlier demo's, whose contents are replaced")
      ->capture_default_str();
  command->add_option("--sentences", *sentences, "Prompt sentences to simulate per emotion")->capture_default_str();
  command->add_option("--actor", *actor,
                      "The simulated actor (`facecap simulate --actor`): realistic (asymmetric, emotion as a process, "
                      "sliding references, tracker artefacts) or simple (what the accuracy tests are calibrated on)")
      ->check(CLI::IsMember({"simple", "realistic"}))
      ->capture_default_str();
  command->callback([out, sentences, actor] {
    sim::ActorModel model = sim::ActorModel::kRealistic;
    sim::ParseActorModel(*actor, model);
    if (const int status = RunDemo(*out, *sentences, model); status != 0) throw Error("the demo failed");
  });
}

}  // namespace facecap::cli
