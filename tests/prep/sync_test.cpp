// The sync stage against the simulator's truth: offsets and drift from pulse trains (session and
// per-take recordings, either polarity), start/stop pulses and LTC; per-take audio that starts at
// the first frame; clear errors for a channel without sync, a frame-count mismatch and a missing
// file. PrepTakes and the SessionContext are built straight from the session folder.
#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>

#include <gtest/gtest.h>

#include "core/io/audio_file.h"
#include "core/io/audio_stream.h"
#include "core/io/textgrid.h"
#include "prep/sync_channel.h"
#include "prep/sync_detect.h"
#include "prep/sync_stage.h"
#include "sim/sync_signal.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using prep::PrepTake;
using prep::SessionContext;
using prep::SyncOptions;

// A simulated session loaded as the pipeline would: context plus takes in capture order.
struct Loaded {
  SessionContext context;
  std::vector<std::unique_ptr<PrepTake>> takes;
  std::vector<PrepTake*> Pointers() const {
    std::vector<PrepTake*> out;
    for (const auto& take : takes) out.push_back(take.get());
    return out;
  }
};

Loaded Load(const fs::path& dir) {
  Loaded loaded;
  loaded.context.session_dir = dir;
  loaded.context.info = core::SessionInfo::Load(dir / "session.json");
  for (const auto& entry : fs::directory_iterator(dir / "takes")) {
    auto take = std::make_unique<PrepTake>();
    take->id = entry.path().filename().string();
    take->take_dir = entry.path();
    take->info = core::TakeInfo::Load(entry.path() / "take.json");
    loaded.takes.push_back(std::move(take));
  }
  std::sort(loaded.takes.begin(), loaded.takes.end(), [](const auto& a, const auto& b) {
    return a->info.capture_start_s.value_or(0) < b->info.capture_start_s.value_or(0);
  });
  return loaded;
}

fs::path Simulate(const fs::path& out, int sentences, std::vector<Emotion> emotions, sim::AudioMode audio,
                  sim::SyncMode sync, std::uint64_t salt, sim::ActorModel actor = sim::ActorModel::kSimple) {
  auto options = SmallSession(out, sentences, std::move(emotions), Seed() + salt);
  options.actor_model = actor;
  options.max_drift_ppm = 20;  // observable over a short session
  options.audio = audio;
  options.sync = sync;
  sim::Simulate(options);
  return out;
}

// Checks every take's fitted offset and the drift against truth/; returns the worst offset error.
double ExpectMatchesTruth(const Loaded& loaded, const prep::SessionSyncResult& result, double max_offset_error_s,
                          double max_drift_error_ppm) {
  const auto session_truth = ReadJson(loaded.context.session_dir / "truth" / "session.json");
  EXPECT_NEAR(result.drift_ppm, session_truth["drift_ppm"].get<double>(), max_drift_error_ppm);
  double worst = 0;
  for (const auto& take : loaded.takes) {
    const auto truth = ReadJson(loaded.context.session_dir / "truth" / take->id / "sync.json");
    EXPECT_EQ(take->audio_file, truth["audio_file"].get<std::string>()) << take->id;
    EXPECT_EQ(take->drift_ppm, result.drift_ppm);
    if (!take->audio_offset_s) {
      ADD_FAILURE() << take->id << " has no offset";
      continue;
    }
    const double error = std::abs(*take->audio_offset_s - truth["offset_s"].get<double>());
    EXPECT_LT(error, max_offset_error_s) << take->id;
    worst = std::max(worst, error);
  }
  return worst;
}

std::string ErrorOf(const std::function<void()>& run) {
  try {
    run();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

// Start of the first 2 ms window whose speech RMS exceeds `level`, seconds; −1 when none.
double SpeechOnset(const core::AudioTrack& audio, int channel, double level) {
  const auto window = static_cast<std::int64_t>(0.002 * audio.rate_hz);
  for (std::int64_t at = 0; at + window <= audio.frame_count(); at += window / 4) {
    double sum = 0;
    for (std::int64_t i = at; i < at + window; ++i) sum += audio.samples(i, channel) * audio.samples(i, channel);
    if (std::sqrt(sum / static_cast<double>(window)) > level) return static_cast<double>(at) / audio.rate_hz;
  }
  return -1;
}

class SessionPulses : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    Simulate(*dir_ / "s", 3, {Emotion::kNeutral, Emotion::kHappy, Emotion::kAngry}, sim::AudioMode::kSession,
             sim::SyncMode::kPulses, 0);
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path Dir() { return *dir_ / "s"; }
  static TempDir* dir_;
};
TempDir* SessionPulses::dir_ = nullptr;

TEST_F(SessionPulses, OffsetsDriftAndMatchesFollowTheTruth) {
  Loaded loaded = Load(Dir());
  ASSERT_EQ(loaded.takes.size(), 9u);
  const auto result = prep::FitSessionSync(loaded.context, loaded.Pointers(), {});
  ASSERT_EQ(result.files.size(), 1u);
  EXPECT_EQ(result.files[0].mode, SyncOptions::kPulses);
  EXPECT_EQ(result.files[0].polarity, 1);
  EXPECT_EQ(result.files[0].captures_found, 9);
  EXPECT_TRUE(result.files[0].unmatched_captures.empty());
  const double worst = ExpectMatchesTruth(loaded, result, 0.2e-3, 2.0);
  // Capture i went to the i-th take in capture order.
  for (std::size_t t = 0; t < loaded.takes.size(); ++t)
    EXPECT_EQ(loaded.takes[t]->info.history.back().details["capture"].get<int>(), static_cast<int>(t) + 1);
  EXPECT_LT(result.jitter_rms_ms, 0.02);
  EXPECT_LT(result.jitter_max_ms, 0.1);
  const auto truth = ReadJson(Dir() / "truth" / "session.json");
  std::cout << "pulses/session: worst offset error " << worst * 1e3 << " ms, drift " << result.drift_ppm << " ppm (truth "
            << truth["drift_ppm"].get<double>() << "), jitter RMS " << result.jitter_rms_ms << " ms, max "
            << result.jitter_max_ms << " ms over " << result.edges << " edges\n";
}

TEST_F(SessionPulses, PerTakeAudioStartsAtTheFirstFrame) {
  Loaded loaded = Load(Dir());
  prep::FitSessionSync(loaded.context, loaded.Pointers(), {});
  const core::AudioTrack source = io::ReadAudio(Dir() / "audio" / "session.wav");
  double worst_phone = 0;
  for (const auto& take : loaded.takes) {
    const prep::SyncSummary summary = prep::RunSync(*take, loaded.context, {});
    ASSERT_TRUE(fs::exists(take->take_dir / "audio.wav")) << take->id;
    const core::AudioTrack written = io::ReadAudio(take->take_dir / "audio.wav");
    EXPECT_EQ(written.channel_count(), 2);
    EXPECT_EQ(written.frame_count(), summary.samples);
    // In the recording's own encoding (PCM 16), its samples exactly: copied, not decoded.
    EXPECT_EQ(io::AudioReader(take->take_dir / "audio.wav").stored_encoding(), io::AudioEncoding::kPcm16) << take->id;
    ASSERT_LE(summary.first_sample + summary.samples, source.frame_count());
    EXPECT_TRUE(written.samples == source.samples.middleRows(summary.first_sample, summary.samples)) << take->id;
    const double frames = static_cast<double>(take->info.frames);
    EXPECT_NEAR(written.duration_s(), frames / 60.0, 1e-3) << take->id;
    EXPECT_EQ(summary.padded_samples, 0);
    EXPECT_EQ(take->info.history.back().stage, core::Stage::kSync);
    EXPECT_EQ(take->info.history.back().details["step"], "cut");
    // Same onset as the source at the true offset (the cut is exact to a sample) …
    const auto truth = ReadJson(Dir() / "truth" / take->id / "sync.json");
    const double onset = SpeechOnset(written, 0, 0.01);
    ASSERT_GT(onset, 0) << take->id;
    // … and where the truth says the first phone starts (energy onset lags soft onsets a little).
    const core::Annotation phones = io::ReadTextGrid(Dir() / "truth" / take->id / "phones.TextGrid");
    double first_phone = -1;
    for (const auto& interval : phones.FindTier("phones")->intervals)
      if (interval.label != "_" && !interval.label.empty()) {
        first_phone = interval.start_s;
        break;
      }
    const double error = onset - first_phone;
    EXPECT_GT(error, -0.003) << take->id;
    EXPECT_LT(error, 0.015) << take->id;
    worst_phone = std::max(worst_phone, std::abs(error));
    // The written speech is the source's samples from the true first frame.
    const auto first = std::llround(truth["offset_s"].get<double>() * source.rate_hz);
    EXPECT_LE(std::abs(summary.first_sample - first), 1) << take->id;
  }
  std::cout << "speech onset vs first true phone: worst " << worst_phone * 1e3 << " ms\n";
}

TEST_F(SessionPulses, InvertedPolarityGivesTheSameFit) {
  TempDir copy;
  fs::copy(Dir(), copy / "s", fs::copy_options::recursive);
  core::AudioTrack audio = io::ReadAudio(copy / "s" / "audio" / "session.wav");
  audio.samples.col(1) *= -1.0f;
  io::WriteAudio(audio, copy / "s" / "audio" / "session.wav", io::AudioEncoding::kPcm16);
  Loaded loaded = Load(copy / "s");
  const auto result = prep::FitSessionSync(loaded.context, loaded.Pointers(), {});
  EXPECT_EQ(result.files[0].polarity, -1);
  ExpectMatchesTruth(loaded, result, 0.2e-3, 2.0);
}

// A recording libsndfile must decode (FLAC) is scanned from its decoded sync channel: the same
// samples, so the same fit to the last bit; its cuts are float 32 with the same samples, and a
// take that runs past the end of its recording is padded with zeros.
TEST_F(SessionPulses, AFlacRecordingGivesTheSameFitAndFloatCuts) {
  Loaded wav = Load(Dir());
  const auto wav_fit = prep::FitSessionSync(wav.context, wav.Pointers(), {});
  TempDir copy;
  fs::copy(Dir(), copy / "s", fs::copy_options::recursive);
  const core::AudioTrack source = io::ReadAudio(Dir() / "audio" / "session.wav");
  io::WriteAudio(source, copy / "s" / "audio" / "session.flac", io::AudioEncoding::kPcm16);
  ASSERT_FALSE(io::AudioReader(copy / "s" / "audio" / "session.flac").stored_encoding());  // decoded
  Loaded flac = Load(copy / "s");
  for (auto& take : flac.takes) take->info.audio_file = "audio/session.flac";
  const auto flac_fit = prep::FitSessionSync(flac.context, flac.Pointers(), {});
  EXPECT_EQ(flac_fit.drift_ppm, wav_fit.drift_ppm);
  EXPECT_EQ(flac_fit.jitter_max_ms, wav_fit.jitter_max_ms);
  EXPECT_EQ(flac_fit.edges, wav_fit.edges);
  ASSERT_EQ(flac.takes.size(), wav.takes.size());
  for (std::size_t t = 0; t < flac.takes.size(); ++t) {
    PrepTake& take = *flac.takes[t];
    ASSERT_TRUE(take.audio_offset_s) << take.id;
    EXPECT_EQ(*take.audio_offset_s, *wav.takes[t]->audio_offset_s) << take.id;
    const prep::SyncSummary cut = prep::RunSync(take, flac.context, {});
    EXPECT_EQ(io::AudioReader(cut.output).stored_encoding(), io::AudioEncoding::kFloat32) << take.id;
    const core::AudioTrack written = io::ReadAudio(cut.output);
    EXPECT_TRUE(written.samples == source.samples.middleRows(cut.first_sample, cut.samples)) << take.id;
  }
  // The last take moved to end 0.5 s after the recording does.
  PrepTake& last = *flac.takes.back();
  const double rate = source.rate_hz;
  last.audio_offset_s = static_cast<double>(source.frame_count()) / rate + 0.5 -
                        static_cast<double>(last.info.frames) / last.info.rate_hz;
  const prep::SyncSummary padded = prep::RunSync(last, flac.context, {});
  const std::int64_t inside = source.frame_count() - padded.first_sample;
  EXPECT_EQ(padded.padded_samples, padded.samples - inside);
  EXPECT_NEAR(static_cast<double>(padded.padded_samples), 0.5 * rate, 10);  // and the drift over the take
  const core::AudioTrack written = io::ReadAudio(padded.output);
  ASSERT_EQ(written.frame_count(), padded.samples);
  EXPECT_TRUE(written.samples.topRows(inside) == source.samples.bottomRows(inside));
  EXPECT_EQ(written.samples.bottomRows(padded.padded_samples).cwiseAbs().maxCoeff(), 0.0f);
}

TEST_F(SessionPulses, ChannelWithoutSyncIsAClearError) {
  Loaded loaded = Load(Dir());
  SyncOptions options;
  options.channel = 0;  // speech
  const std::string message = ErrorOf([&] { prep::FitSessionSync(loaded.context, loaded.Pointers(), options); });
  EXPECT_NE(message.find("take " + loaded.takes.front()->id + ", sync:"), std::string::npos) << message;
  EXPECT_NE(message.find("no pulse train"), std::string::npos) << message;
  EXPECT_NE(message.find("channel 1 of audio/session.wav"), std::string::npos) << message;
  EXPECT_NE(message.find("searched 0–"), std::string::npos) << message;
}

// A take whose capture is not in the audio fails alone: the others are fitted without it.
TEST_F(SessionPulses, FrameCountMismatchFailsThatTakeOnly) {
  Loaded loaded = Load(Dir());
  PrepTake& bad = *loaded.takes[4];
  bad.info.frames += 7;
  const auto result = prep::FitSessionSync(loaded.context, loaded.Pointers(), {});
  ASSERT_EQ(result.failed_takes.size(), 1u);
  const std::string& message = result.failed_takes.at(bad.id);
  EXPECT_NE(message.find("take " + bad.id + ", sync: no capture of " + std::to_string(bad.info.frames) +
                         " frames"),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("captures (frames at audio time): "), std::string::npos) << message;
  EXPECT_FALSE(bad.audio_offset_s);
  for (std::size_t t = 0; t < loaded.takes.size(); ++t) {
    if (t == 4) continue;
    ASSERT_TRUE(loaded.takes[t]->audio_offset_s) << loaded.takes[t]->id;
    const auto truth = ReadJson(loaded.context.session_dir / "truth" / loaded.takes[t]->id / "sync.json");
    EXPECT_NEAR(*loaded.takes[t]->audio_offset_s, truth["offset_s"].get<double>(), 50e-6) << loaded.takes[t]->id;
  }
}

TEST_F(SessionPulses, MissingAudioFileAndUnfittedTakeAreClearErrors) {
  Loaded loaded = Load(Dir());
  loaded.takes[0]->info.audio_file = "audio/elsewhere.wav";
  loaded.takes[1]->info.audio_file.reset();
  const auto result = prep::FitSessionSync(loaded.context, loaded.Pointers(), {});
  ASSERT_EQ(result.failed_takes.size(), 2u);
  const std::string& message = result.failed_takes.at(loaded.takes[0]->id);
  EXPECT_NE(message.find("take " + loaded.takes[0]->id + ", sync: audio file audio/elsewhere.wav not found"),
            std::string::npos)
      << message;
  EXPECT_NE(result.failed_takes.at(loaded.takes[1]->id).find("facecap audio import"), std::string::npos);
  EXPECT_TRUE(loaded.takes[2]->audio_offset_s);  // the rest of the session syncs
  const std::string unfitted = ErrorOf([&] { prep::RunSync(*loaded.takes[1], loaded.context, {}); });
  EXPECT_NE(unfitted.find("run FitSessionSync"), std::string::npos) << unfitted;
}

// A take trimmed in the studio keeps rows kept_first.. of its capture: sync finds the capture by
// its whole frame count (the pulses are all in the audio) and places the take's new frame 0.
TEST_F(SessionPulses, ATrimmedTakeIsFoundByItsWholeCapture) {
  Loaded loaded = Load(Dir());
  PrepTake& take = *loaded.takes[2];
  const std::int64_t before = take.info.frames, kept_first = 30;
  take.info.frames = before - kept_first - 10;
  *take.info.capture_start_s += kept_first / take.info.rate_hz;
  take.info.AddHistory(core::Stage::kStudioTrim, {{"kept_first", kept_first}, {"kept_last", before - 11},
                                                  {"frames_before", before}, {"frames_after", take.info.frames}});
  const auto result = prep::FitSessionSync(loaded.context, loaded.Pointers(), {});
  EXPECT_TRUE(result.failed_takes.empty()) << result.failed_takes.begin()->second;
  const auto truth = ReadJson(loaded.context.session_dir / "truth" / take.id / "sync.json");
  const double scale = 1.0 + 1e-6 * truth["drift_ppm"].get<double>();
  ASSERT_TRUE(take.audio_offset_s);
  EXPECT_NEAR(*take.audio_offset_s, truth["offset_s"].get<double>() + kept_first / take.info.rate_hz * scale, 50e-6);
  EXPECT_EQ(take.info.history.back().details["capture_frames"], before);
  EXPECT_LT(result.jitter_max_ms, 0.05);
}

TEST_F(SessionPulses, StartStopPulses) {
  // Re-render the sync channel as one pulse at the first frame and one at the end of the last
  // frame period per capture, through the same recorder chain.
  TempDir copy;
  fs::copy(Dir(), copy / "s", fs::copy_options::recursive);
  core::AudioTrack audio = io::ReadAudio(copy / "s" / "audio" / "session.wav");
  Loaded loaded = Load(copy / "s");
  const double scale = 1 + 1e-6 * ReadJson(Dir() / "truth" / "session.json")["drift_ppm"].get<double>();
  std::vector<double> times;
  for (const auto& take : loaded.takes) {
    const double offset = ReadJson(Dir() / "truth" / take->id / "sync.json")["offset_s"];
    times.push_back(offset);
    times.push_back(offset + static_cast<double>(take->info.frames) / 60.0 * scale);
  }
  std::vector<float> sync(static_cast<std::size_t>(audio.frame_count()), 0.0f);
  sim::SyncSignalOptions signal;
  sim::AddFramePulses(times, scale / 60.0, audio.rate_hz, signal, sync);
  auto rng = Rng(7);
  sim::ApplyRecorderChain(audio.rate_hz, signal, rng, sync);
  for (std::int64_t i = 0; i < audio.frame_count(); ++i) audio.samples(i, 1) = sync[static_cast<std::size_t>(i)];
  io::WriteAudio(audio, copy / "s" / "audio" / "session.wav", io::AudioEncoding::kPcm16);
  const auto result = prep::FitSessionSync(loaded.context, loaded.Pointers(), {});
  EXPECT_EQ(result.files[0].mode, SyncOptions::kStartStop);
  EXPECT_EQ(result.edges, 18);
  ExpectMatchesTruth(loaded, result, 0.2e-3, 2.0);
}

TEST(SyncStage, PerTakeAudioFiles) {
  TempDir dir;
  Simulate(dir / "s", 2, {Emotion::kSad, Emotion::kHappy}, sim::AudioMode::kPerTake, sim::SyncMode::kPulses, 11);
  Loaded loaded = Load(dir / "s");
  const auto result = prep::FitSessionSync(loaded.context, loaded.Pointers(), {});
  EXPECT_EQ(result.files.size(), 4u);
  const double worst = ExpectMatchesTruth(loaded, result, 0.2e-3, 2.0);
  EXPECT_LT(result.jitter_max_ms, 0.1);
  for (const auto& take : loaded.takes) prep::RunSync(*take, loaded.context, {});
  std::cout << "pulses/per-take: worst offset error " << worst * 1e3 << " ms, drift error "
            << result.drift_ppm - ReadJson(dir / "s" / "truth" / "session.json")["drift_ppm"].get<double>()
            << " ppm, jitter RMS " << result.jitter_rms_ms << " ms\n";
}

// The realistic actor speaks at varying rates and its movements keep their own clock; the sync
// signal is the tracker's, so the same bounds hold (issue 18).
TEST(SyncStage, RealisticActorSessionMeetsTheSameBounds) {
  TempDir dir;
  Simulate(dir / "s", 2, {Emotion::kNeutral, Emotion::kSurprised}, sim::AudioMode::kSession, sim::SyncMode::kPulses, 41,
           sim::ActorModel::kRealistic);
  Loaded loaded = Load(dir / "s");
  const auto result = prep::FitSessionSync(loaded.context, loaded.Pointers(), {});
  ASSERT_EQ(result.files.size(), 1u);
  EXPECT_EQ(result.files[0].captures_found, 4);
  const double worst = ExpectMatchesTruth(loaded, result, 0.2e-3, 2.0);
  EXPECT_LT(result.jitter_rms_ms, 0.02);
  EXPECT_LT(result.jitter_max_ms, 0.1);
  std::cout << "pulses/session, realistic actor: worst offset error " << worst * 1e3 << " ms, jitter RMS "
            << result.jitter_rms_ms << " ms\n";
}

TEST(SyncStage, LtcSessionRecording) {
  TempDir dir;
  Simulate(dir / "s", 2, {Emotion::kNeutral, Emotion::kAngry}, sim::AudioMode::kSession, sim::SyncMode::kLtc, 21);
  Loaded loaded = Load(dir / "s");
  const auto result = prep::FitSessionSync(loaded.context, loaded.Pointers(), {});
  ASSERT_EQ(result.files.size(), 1u);
  EXPECT_EQ(result.files[0].mode, SyncOptions::kLtc);
  const double worst = ExpectMatchesTruth(loaded, result, 0.2e-3, 2.0);
  EXPECT_LT(result.jitter_rms_ms, 0.02);
  EXPECT_LT(result.jitter_max_ms, 0.05);
  std::cout << "LTC/session: worst offset error " << worst * 1e3 << " ms, drift error "
            << result.drift_ppm - ReadJson(dir / "s" / "truth" / "session.json")["drift_ppm"].get<double>()
            << " ppm, jitter RMS " << result.jitter_rms_ms << " ms, max " << result.jitter_max_ms << " ms over "
            << result.edges << " frames\n";
}

TEST(SyncStage, LtcPerTakeFiles) {
  TempDir dir;
  Simulate(dir / "s", 1, {Emotion::kNeutral, Emotion::kSad}, sim::AudioMode::kPerTake, sim::SyncMode::kLtc, 31);
  Loaded loaded = Load(dir / "s");
  SyncOptions options;
  options.mode = SyncOptions::kLtc;
  const auto result = prep::FitSessionSync(loaded.context, loaded.Pointers(), options);
  const double worst = ExpectMatchesTruth(loaded, result, 0.2e-3, 5.0);
  EXPECT_LT(result.jitter_max_ms, 0.05);
  std::cout << "LTC/per-take: worst offset error " << worst * 1e3 << " ms, drift error "
            << result.drift_ppm - ReadJson(dir / "s" / "truth" / "session.json")["drift_ppm"].get<double>()
            << " ppm, jitter max " << result.jitter_max_ms << " ms\n";
}

TEST(SyncDetect, SubSampleEdgesOfEitherPolarity) {
  for (bool inverted : {false, true}) {
    const double rate = 48000, period = 1.0 / 60;
    std::vector<double> times;
    for (int k = 0; k < 120; ++k) times.push_back(0.5 + 0.123456e-3 + k * period);
    std::vector<float> channel(static_cast<std::size_t>(4 * rate), 0.0f);
    sim::SyncSignalOptions signal;
    signal.inverted = inverted;
    sim::AddFramePulses(times, period, rate, signal, channel);
    auto rng = Rng(3);
    sim::ApplyRecorderChain(rate, signal, rng, channel);
    const prep::EdgeScan scan = prep::DetectEdges(prep::ChannelView(channel.data(), static_cast<std::int64_t>(channel.size())));
    EXPECT_EQ(scan.edges.size(), 240u);
    const int polarity = prep::DetectPolarity(scan.edges, rate * period);
    EXPECT_EQ(polarity, inverted ? -1 : 1);
    const auto trains = prep::GroupPulseTrains(prep::LeadingEdges(scan.edges, polarity), rate * period, 16);
    ASSERT_EQ(trains.size(), 1u);
    ASSERT_EQ(trains[0].size(), 120u);
    double worst = 0;
    for (std::size_t k = 0; k < 120; ++k) worst = std::max(worst, std::abs(trains[0][k] / rate - times[k]));
    EXPECT_LT(worst, 40e-6);  // the 8 kHz band limit's ≈ 14 µs delay plus noise
  }
}

// A session-long file: 10 minutes of a 2-channel 48 kHz recording (pulses
// in 4 captures) through the strided view, edges and trains.
TEST(SyncDetect, ScansTenMinutesOfFourCaptures) {  // its speed: bench_prep_stages BM_SyncScan
  const double rate = 48000, period = 1.0 / 60;
  const auto samples = static_cast<std::int64_t>(600 * rate);
  std::vector<double> times;
  for (int c = 0; c < 4; ++c)
    for (int k = 0; k < 6000; ++k) times.push_back(10 + c * 140 + k * period);
  std::vector<float> sync(static_cast<std::size_t>(samples), 0.0f);
  sim::SyncSignalOptions signal;
  sim::AddFramePulses(times, period, rate, signal, sync);
  auto rng = Rng(5);
  sim::ApplyRecorderChain(rate, signal, rng, sync);
  std::vector<float> interleaved(2 * sync.size(), 0.0f);
  for (std::size_t i = 0; i < sync.size(); ++i) interleaved[2 * i + 1] = sync[i];
  const prep::EdgeScan scan = prep::DetectEdges(prep::ChannelView(interleaved.data() + 1, samples, 2));
  const auto trains = prep::GroupPulseTrains(prep::LeadingEdges(scan.edges, prep::DetectPolarity(scan.edges, rate * period)),
                                             rate * period, 16);
  ASSERT_EQ(trains.size(), 4u);
  for (const auto& train : trains) EXPECT_EQ(train.size(), 6000u);
}

// The detectors read a recording's own 16- or 24-bit samples from its file, window by window
// (prep/sync_channel.h), and find exactly what they find in the same samples held as float; LTC
// the same. An hour-long channel is scanned in parts on every core: the parts here are small
// enough that a scan with pulses across their borders is tried.
TEST(SyncDetect, ARecordingReadInWindowsFindsWhatItsFloatsFind) {
  const double rate = 48000, period = 1.0 / 60;
  std::vector<double> times;
  for (int k = 0; k < 11000; ++k) times.push_back(0.7 + k * period);  // 185 s: 2 parts of 2^22 samples
  core::AudioTrack audio(2, static_cast<std::int64_t>(190 * rate), rate);
  audio.samples.setZero();
  std::vector<float> sync(static_cast<std::size_t>(audio.frame_count()), 0.0f);
  sim::SyncSignalOptions signal;
  sim::AddFramePulses(times, period, rate, signal, sync);
  auto rng = Rng(9);
  sim::ApplyRecorderChain(rate, signal, rng, sync);
  for (std::size_t i = 0; i < sync.size(); ++i) audio.samples(static_cast<std::int64_t>(i), 1) = sync[i];
  TempDir dir;
  for (const io::AudioEncoding encoding : {io::AudioEncoding::kPcm16, io::AudioEncoding::kPcm24}) {
    io::WriteAudio(audio, dir / "r.wav", encoding);
    const core::AudioTrack stored = io::ReadAudio(dir / "r.wav");  // what the file holds, as float
    const io::AudioReader recording(dir / "r.wav");
    const auto from_file = prep::DetectEdges(*prep::OpenSyncChannel(recording, 1));
    const auto from_memory = prep::DetectEdges(prep::ChannelView(stored.samples.data() + 1, stored.frame_count(), 2));
    ASSERT_EQ(from_memory.edges.size(), 22000u);
    ASSERT_EQ(from_file.edges.size(), from_memory.edges.size());
    EXPECT_EQ(from_file.threshold, from_memory.threshold);
    for (std::size_t k = 0; k < from_memory.edges.size(); ++k) {
      ASSERT_EQ(from_file.edges[k].position, from_memory.edges[k].position) << k;
      ASSERT_EQ(from_file.edges[k].height, from_memory.edges[k].height) << k;
    }
    // Against one window over all of it: the edges of one pass.
    double worst = 0;
    for (std::size_t k = 0; k < 22000; k += 2)
      worst = std::max(worst, std::abs(from_memory.edges[k].position / rate - times[k / 2]));
    EXPECT_LT(worst, 40e-6);
  }
}

TEST(SyncDetect, TimecodeFramesAndOptions) {
  EXPECT_EQ(prep::TimecodeToFrames("10:00:00:00", 30), 36000LL * 30);
  EXPECT_EQ(prep::TimecodeToFrames("00:00:01:05", 25), 30);
  EXPECT_EQ(prep::TimecodeToFrames("00:00:01:25", 25), -1);
  EXPECT_EQ(prep::TimecodeToFrames("garbage", 25), -1);
  SyncOptions options;
  options.max_jitter_ms = 0;
  EXPECT_THROW(options.Check(), OptionsError);
  options = {};
  options.channel = -2;
  EXPECT_THROW(options.Check(), OptionsError);
}

}  // namespace
}  // namespace facecap::test
