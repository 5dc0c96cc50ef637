// A capture day end to end, with real processes and a real audio path: a private PulseAudio
// daemon with a null sink is the audio interface; `facecap tracker-sim --audio-out` serves a
// simulated session's takes and plays each take's audio (speech + the tracker's sync pulses, on
// the recorder's drifting clock) into the sink as its capture runs; `facecap record --audio`
// records the markers from the tracker and the audio from the sink's monitor; `facecap prep`
// finds each take in its recording by the sync pulses and builds the corpus. The recorded markers
// must equal the served ones, and prep's offset of each take in its recording must agree with the
// simulator's truth within 0.2 ms. And the DAT path: markers recorded alone, the audio from a
// separate recorder brought in by `facecap audio import`, the same corpus as the simulated session's.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include <gtest/gtest.h>

#include "acquisition/audio/pulse_server.h"
#include "core/io/audio_file.h"
#include "core/io/c3d.h"
#include "core/io/file_util.h"
#include "core/take_info.h"
#include "prep/corpus_reader.h"
#include "sim/simulator.h"
#include "tests/e2e/e2e_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;

// Where sample 0 of `recording` lies in `source` (a sample index), found by exact sample
// matching around `near` (both channels, 512 samples where the sync channel carries signal):
// the audio path copies float samples unchanged, so only the true position matches.
std::optional<std::int64_t> LocateRecording(const core::AudioTrack& recording, const core::AudioTrack& source,
                                            std::int64_t near, std::int64_t radius) {
  const int channels = recording.channel_count();
  if (channels != source.channel_count()) return std::nullopt;
  std::int64_t k = 0;
  while (k < recording.frame_count() && std::abs(recording.samples(k, 1)) < 0.05f) ++k;
  constexpr std::int64_t kWindow = 512;
  if (k + kWindow > recording.frame_count()) return std::nullopt;
  for (std::int64_t p = std::max<std::int64_t>(near - radius, 0); p <= near + radius; ++p) {
    if (p + k + kWindow > source.frame_count()) break;
    bool same = true;
    for (std::int64_t i = 0; i < kWindow && same; ++i)
      for (int c = 0; c < channels && same; ++c) same = recording.samples(k + i, c) == source.samples(p + k + i, c);
    if (same) return p;
  }
  return std::nullopt;
}

TEST(CaptureDay, TrackerAudioOutRecordAudioPrepCorpus) {
  acq::PrivatePulseServer audio_interface;
  TempDir dir;
  sim::SimulationOptions simulation;
  simulation.out_dir = dir / "sim";
  simulation.sentences = 2;
  simulation.emotions = {core::Emotion::kHappy};
  simulation.seed = Seed();
  sim::Simulate(simulation);

  // The lab's session, set up before the day: the actor's session details and layout, the prompt
  // list, and (standing in for the aligner) the time-aligned transcription of each sentence.
  const fs::path rec = dir / "rec";
  fs::create_directories(rec);
  for (const char* name : {"session.json", "layout.json", "prompts.tsv"}) fs::copy_file(dir / "sim" / name, rec / name);
  for (const char* id : {"s001-happy-1", "s002-happy-1"}) {
    fs::create_directories(rec / "truth" / id);
    fs::copy_file(dir / "sim" / "truth" / id / "phones.TextGrid", rec / "truth" / id / "phones.TextGrid");
  }

  TrackerProcess tracker(FACECAP_CLI,
                         "--wait-for-start --session " + Quote(dir / "sim") + " --audio-out " +
                             audio_interface.sink_url() + " --audio-server " + Quote(audio_interface.server()),
                         dir / "tracker.log");
  ASSERT_GT(tracker.port(), 0) << ReadText(dir / "tracker.log");
  const auto [status, out] =
      RunCommand(std::string("'") + FACECAP_CLI + "' record --quiet --drive --takes 2 --emotion happy --prompts " +
                 Quote(dir / "sim" / "prompts.tsv") + " --session " + Quote(rec) + " --source qtm://127.0.0.1:" +
                 std::to_string(tracker.port()) + " --audio " + audio_interface.monitor_url() + " --audio-server " +
                 Quote(audio_interface.server()));
  ASSERT_EQ(status, 0) << out;

  for (const char* id : {"s001-happy-1", "s002-happy-1"}) {
    const core::Take served = io::ReadC3d(dir / "sim" / "takes" / id / "markers.c3d");
    const core::Take recorded = io::ReadC3d(rec / "takes" / id / "markers.c3d");
    EXPECT_TRUE(SamePositions(served, recorded)) << id;
    const core::TakeInfo info = core::TakeInfo::Load(core::TakeInfoPath(rec, id));
    ASSERT_EQ(info.audio_file, "takes/" + std::string(id) + "/recording.wav") << out;
    ASSERT_TRUE(info.recording && info.recording->audio_samples && info.recording->audio_offset_estimate_s);
    // The host clock places frame 0 inside the recording (how well: below, against the truth).
    EXPECT_GT(*info.recording->audio_offset_estimate_s, 0.0) << id;
    EXPECT_LT(*info.recording->audio_offset_estimate_s, 1.0) << id;
  }

  const auto [prep_status, prep_out] = RunCommand(std::string("'") + FACECAP_CLI + "' prep --quiet --truth-labels " +
                                                  "--test-sentences 1 " + Quote(rec));
  ASSERT_EQ(prep_status, 0) << prep_out;
  const core::AudioTrack session_audio = io::ReadAudio(dir / "sim" / "audio" / "session.wav");
  for (const char* id : {"s001-happy-1", "s002-happy-1"}) {
    const core::TakeInfo info = core::TakeInfo::Load(core::TakeInfoPath(rec, id));
    const core::HistoryEntry* fit = info.LastEntry(core::Stage::kSync, "offset_s");
    ASSERT_NE(fit, nullptr) << id << "\n" << prep_out;
    // Truth: where the recording starts in the session audio the tracker played, and where the
    // simulator put the take's frame 0 in that audio.
    const auto truth = nlohmann::json::parse(ReadText(dir / "sim" / "truth" / id / "sync.json"));
    const double frame0_in_session = truth["offset_s"].get<double>();
    const core::AudioTrack recording = io::ReadAudio(rec / info.audio_file.value());
    const auto start = LocateRecording(recording, session_audio, std::llround(frame0_in_session * recording.rate_hz),
                                       std::llround(2.0 * recording.rate_hz));
    ASSERT_TRUE(start) << id << ": the recording is not a copy of the played session audio";
    const double truth_offset_s = frame0_in_session - static_cast<double>(*start) / recording.rate_hz;
    const double prep_offset_s = fit->details["offset_s"].get<double>();
    EXPECT_LT(std::abs(prep_offset_s - truth_offset_s), 0.2e-3) << id << ": prep " << prep_offset_s << " s, truth "
                                                                << truth_offset_s << " s";
    // The sound card plays in step with the capture (the tracker announces frame 0 ahead), so
    // the host clock alone is off by the audio path's latency only: a few ms, well under 0.1 s.
    EXPECT_LT(std::abs(*info.recording->audio_offset_estimate_s - truth_offset_s), 0.1) << id;
    std::printf("%s: frame 0 at %.6f s of its recording (truth %.6f s, error %.2f us; host-clock estimate %.4f s)\n",
                id, prep_offset_s, truth_offset_s, 1e6 * (prep_offset_s - truth_offset_s),
                info.recording->audio_offset_estimate_s.value_or(0.0));
  }
  const prep::Corpus corpus = prep::ReadCorpus(rec / "corpus.h5");
  ASSERT_EQ(corpus.utterances.size(), 2u);
  for (const auto& utterance : corpus.utterances) {
    EXPECT_GT(utterance.frames(), 100);
    EXPECT_FALSE(utterance.phones.empty());
  }
}

// The DAT path: the markers recorded from the tracker alone, the audio on a separate recorder
// (the simulated session-long recording), brought together by `facecap audio import`; prep then
// gives the corpus that prepping the simulated session directly gives.
TEST(CaptureDay, MarkersOnlyThenAudioImportGivesTheSessionsCorpus) {
  TempDir dir;
  sim::SimulationOptions simulation;
  simulation.out_dir = dir / "sim";
  simulation.sentences = 2;
  simulation.emotions = {core::Emotion::kSad};
  simulation.seed = Seed() + 1;
  sim::Simulate(simulation);
  const fs::path rec = dir / "rec";
  fs::create_directories(rec);
  for (const char* name : {"session.json", "layout.json", "prompts.tsv"}) fs::copy_file(dir / "sim" / name, rec / name);
  // The forced aligner ran on the separate recorder's file: its labels are in that file's time.
  fs::copy(dir / "sim" / "labels", rec / "labels", fs::copy_options::recursive);
  {
    TrackerProcess tracker(FACECAP_CLI, "--wait-for-start --session " + Quote(dir / "sim"), dir / "tracker.log");
    ASSERT_GT(tracker.port(), 0) << ReadText(dir / "tracker.log");
    const auto [status, out] = RunCommand(std::string("'") + FACECAP_CLI + "' record --quiet --drive --takes 2 --emotion sad " +
                                          "--prompts " + Quote(dir / "sim" / "prompts.tsv") + " --session " + Quote(rec) +
                                          " --source qtm://127.0.0.1:" + std::to_string(tracker.port()));
    ASSERT_EQ(status, 0) << out;
  }
  for (const char* id : {"s001-sad-1", "s002-sad-1"})
    ASSERT_FALSE(core::TakeInfo::Load(core::TakeInfoPath(rec, id)).audio_file) << id << " was recorded without audio";

  const auto [import_status, import_out] = RunCommand(std::string("'") + FACECAP_CLI + "' audio import --quiet " + Quote(rec) +
                                                      " " + Quote(dir / "sim" / "audio" / "session.wav"));
  ASSERT_EQ(import_status, 0) << import_out;
  for (const char* id : {"s001-sad-1", "s002-sad-1"})
    EXPECT_EQ(core::TakeInfo::Load(core::TakeInfoPath(rec, id)).audio_file, "audio/session.wav") << id << "\n" << import_out;
  for (const fs::path& session : {rec, dir / "sim"}) {
    const auto [prep_status, prep_out] =
        RunCommand(std::string("'") + FACECAP_CLI + "' prep --quiet --test-sentences 1 " + Quote(session));
    ASSERT_EQ(prep_status, 0) << prep_out;
  }
  const prep::Corpus recorded = prep::ReadCorpus(rec / "corpus.h5");
  const prep::Corpus direct = prep::ReadCorpus(dir / "sim" / "corpus.h5");
  ASSERT_EQ(recorded.utterances.size(), direct.utterances.size());
  double worst_fap = 0, worst_phone = 0;
  std::int64_t values = 0;
  for (std::size_t u = 0; u < direct.utterances.size(); ++u) {
    const auto& a = recorded.utterances[u];
    const auto& b = direct.utterances[u];
    ASSERT_EQ(a.id, b.id);
    ASSERT_EQ(a.faps.rows(), b.faps.rows()) << a.id;
    for (Eigen::Index i = 0; i < a.faps.size(); ++i) {
      const double x = a.faps.data()[i], y = b.faps.data()[i];
      ASSERT_EQ(std::isnan(x), std::isnan(y)) << a.id;
      if (!std::isnan(x)) worst_fap = std::max(worst_fap, std::abs(x - y)), ++values;
    }
    ASSERT_EQ(a.phones.size(), b.phones.size()) << a.id;
    for (std::size_t p = 0; p < a.phones.size(); ++p) {
      EXPECT_EQ(a.phones[p].label, b.phones[p].label);
      worst_phone = std::max({worst_phone, std::abs(a.phones[p].start_s - b.phones[p].start_s),
                              std::abs(a.phones[p].end_s - b.phones[p].end_s)});
    }
  }
  EXPECT_GT(values, 1000);
  EXPECT_LT(worst_fap, 1e-3);
  EXPECT_LT(worst_phone, 1e-3);
  std::printf("DAT path: %lld FAP values, worst difference %.3g FAPU; worst phone boundary %.3g ms\n",
              static_cast<long long>(values), worst_fap, 1e3 * worst_phone);
}

}  // namespace
}  // namespace facecap::test
