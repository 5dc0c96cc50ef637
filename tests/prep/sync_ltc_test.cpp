// LTC sync that bad signal cannot take down: hiss before the code starts (which used to leave
// libltc unlocked for the rest of the file), bursts, dropouts, clicks, polarity and level changes,
// a generator muted or restarted between captures — each may cost only the frames it touches.
// Decoder cases are built from the simulator's LTC encoder and recorder chain with known frame
// starts; stage cases are simulated sessions checked against truth/<take>/sync.json.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <sstream>

#include <gtest/gtest.h>

#include "core/io/audio_file.h"
#include "core/io/audio_stream.h"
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
using prep::LtcFrame;

constexpr double kRate = 48000;
constexpr int kFps = 30;
constexpr double kFrame = kRate / kFps;   // samples per LTC frame
constexpr double kMaxOffsetErrorS = 50e-6;  // ≈ 2.4 samples; a good fit is within ~20 µs

// Low-level hiss, `rms` full scale: white, or noise-shaped (first difference of white, the
// high-frequency weighting of a noise-shaping converter's floor).
std::vector<float> Hiss(std::size_t n, double rms, bool shaped, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, rms);
  std::vector<float> out(n);
  double previous = normal(rng);
  for (float& v : out) {
    const double w = normal(rng);
    v = static_cast<float>(shaped ? (w - previous) / std::sqrt(2.0) : w);
    previous = w;
  }
  return out;
}

// A sync channel with LTC through the recorder chain, and where each frame truly starts.
struct Code {
  std::vector<float> channel;
  double start = 0;               // sample where frame 0 starts
  int frames = 0;                 // encoded frames
  std::int64_t first_number = 0;  // frame 0's timecode in frames
};

Code MakeCode(double lead_s, double duration_s, const sim::SmpteTimecode& timecode, std::mt19937_64& rng,
              sim::SyncSignalOptions signal = {}) {
  Code code;
  code.channel.assign(static_cast<std::size_t>((lead_s + duration_s + 0.3) * kRate), 0.0f);
  signal.ltc_fps = kFps;
  sim::AddLtc(lead_s, duration_s, timecode, kRate, 0.0, signal, code.channel);
  sim::ApplyRecorderChain(kRate, signal, rng, code.channel);
  code.start = static_cast<double>(std::llround(lead_s * kRate));
  code.frames = static_cast<int>(std::ceil(duration_s * kFps));
  code.first_number = prep::TimecodeToFrames(timecode.ToString(), kFps);
  return code;
}

std::vector<LtcFrame> Decode(const std::vector<float>& channel) {
  return prep::DecodeLtc(prep::ChannelView(channel.data(), static_cast<std::int64_t>(channel.size())), kRate, kFps);
}

struct Range {
  double from = 0, to = 0;  // samples
};

bool Touched(double from, double to, const std::vector<Range>& spoiled) {
  return std::any_of(spoiled.begin(), spoiled.end(), [&](const Range& r) { return r.from < to && r.to > from; });
}

// Every decoded frame carries the timecode of the frame that starts there, refined starts are
// within half a sample of the truth (unless spoiled signal touches them), and every frame clear
// of `spoiled` was decoded — the last one too. Returns "" or what went wrong.
std::string Check(const Code& code, const std::vector<LtcFrame>& frames, const std::vector<Range>& spoiled) {
  std::ostringstream problems;
  std::vector<bool> found(static_cast<std::size_t>(code.frames), false);
  for (const LtcFrame& frame : frames) {
    const std::int64_t j = frame.frame_number - code.first_number;
    const double truth = code.start + static_cast<double>(j) * kFrame;
    if (j < 0 || j >= code.frames || std::abs(frame.position - truth) > 0.5 * kFrame) {
      problems << " wrong timecode " << frame.timecode << " at " << frame.position << ";";
      continue;
    }
    found[static_cast<std::size_t>(j)] = true;
    const double bit = kFrame / 80;  // a spoiled first transition may move the crossing
    if (frame.refined && std::abs(frame.position - truth) > 0.5 && !Touched(truth - bit, truth + bit, spoiled))
      problems << " " << frame.timecode << " refined to " << frame.position - truth << " samples;";
  }
  std::string lost;
  for (int j = 0; j < code.frames; ++j)
    if (!found[static_cast<std::size_t>(j)] && !Touched(code.start + j * kFrame, code.start + (j + 1) * kFrame, spoiled))
      lost += " " + std::to_string(j);
  if (!lost.empty()) problems << " clean frame(s) of " << code.frames << " not decoded:" << lost << ";";
  return problems.str();
}

TEST(SyncLtcDecode, HissBeforeTheCodeStarts) {
  // 20 ms of −34 dBFS hiss before 2 s of code. libltc fed this collapses its bit clock to a few
  // samples and then ignores every real transition as "too long": ~13 % (white) and ~50 %
  // (shaped) of such files used to decode no frame at all.
  auto rng = Rng(1);
  int dead = 0, failed = 0;
  std::string first_problem;
  for (int k = 0; k < 40; ++k) {
    Code code = MakeCode(0.02, 2.0, {10, 0, 0, 0}, rng);
    const auto lead = static_cast<std::size_t>(code.start);
    const std::vector<float> hiss = Hiss(lead, 0.02, k % 2 == 1, rng);
    for (std::size_t i = 0; i < lead; ++i) code.channel[i] += hiss[i];
    const std::vector<LtcFrame> frames = Decode(code.channel);
    dead += frames.size() < 30 ? 1 : 0;
    const std::string problem = Check(code, frames, {{0, code.start}});
    if (!problem.empty() && failed++ == 0) first_problem = "realization " + std::to_string(k) + ":" + problem;
  }
  EXPECT_EQ(dead, 0) << "realizations that decoded (almost) nothing";
  EXPECT_EQ(failed, 0) << "first: " << first_problem;
}

// LTC read from a recording's file, window by window with a bounded history (prep/sync_channel.h),
// decodes to exactly the frames of the same samples held whole as float: positions, timecodes and
// which starts were refined. Dropouts and a restart put stretch ends all over the windows.
TEST(SyncLtcDecode, ARecordingReadInWindowsDecodesAsItsFloats) {
  auto rng = Rng(4);
  Code code = MakeCode(0.3, 20.0, {10, 0, 0, 0}, rng);
  for (double at_s : {3.0, 7.7, 12.1})  // dropouts of a few bit cells to a frame
    for (std::size_t i = 0; i < static_cast<std::size_t>((0.002 + at_s / 200) * kRate); ++i)
      code.channel[static_cast<std::size_t>(at_s * kRate) + i] = 0.0f;
  core::AudioTrack audio(2, static_cast<std::int64_t>(code.channel.size()), kRate);
  audio.samples.setZero();
  for (std::size_t i = 0; i < code.channel.size(); ++i) audio.samples(static_cast<std::int64_t>(i), 0) = code.channel[i];
  TempDir dir;
  for (const io::AudioEncoding encoding : {io::AudioEncoding::kPcm16, io::AudioEncoding::kPcm24}) {
    io::WriteAudio(audio, dir / "ltc.wav", encoding);
    const core::AudioTrack stored = io::ReadAudio(dir / "ltc.wav");
    const io::AudioReader recording(dir / "ltc.wav");
    const std::vector<LtcFrame> from_file = prep::DecodeLtc(*prep::OpenSyncChannel(recording, 0), kRate, kFps);
    const std::vector<LtcFrame> from_memory =
        prep::DecodeLtc(prep::ChannelView(stored.samples.data(), stored.frame_count(), 2), kRate, kFps);
    ASSERT_GT(from_memory.size(), 580u);
    ASSERT_EQ(from_file.size(), from_memory.size());
    for (std::size_t k = 0; k < from_memory.size(); ++k) {
      ASSERT_EQ(from_file[k].position, from_memory[k].position) << k;
      ASSERT_EQ(from_file[k].timecode, from_memory[k].timecode) << k;
      ASSERT_EQ(from_file[k].refined, from_memory[k].refined) << k;
    }
  }
}

TEST(SyncLtcDecode, ShortBadStretchesLoseOnlyTheFramesTheyTouch) {
  auto rng = Rng(2);
  Code code = MakeCode(0.5, 6.0, {1, 2, 3, 4}, rng);
  std::vector<Range> spoiled{{0, code.start}};
  auto spoil = [&](double from_s, const std::vector<float>& with) {  // overwrites from `from_s`
    const auto from = static_cast<std::size_t>(from_s * kRate);
    for (std::size_t i = 0; i < with.size(); ++i) code.channel[from + i] = with[i];
    spoiled.push_back({static_cast<double>(from), static_cast<double>(from + with.size())});
  };
  spoil(1.0, Hiss(2400, 0.3, false, rng));           // a loud burst
  spoil(2.0, std::vector<float>(4800, 0.0f));          // a digital dropout
  spoil(3.0123, {0.9f});                                  // a click
  spoil(4.0, Hiss(1440, 0.02, true, rng));            // 30 ms of hiss instead of the code
  spoil(5.0071, std::vector<float>(3, 0.0f));             // three samples missing
  const std::vector<LtcFrame> frames = Decode(code.channel);
  EXPECT_EQ(Check(code, frames, spoiled), "");
  // 180 frames, of which the stretches touch 2 + 3 + 1 + 1 + 1.
  EXPECT_GE(frames.size(), 172u);
}

TEST(SyncLtcDecode, PolarityAndLevelChanges) {
  struct Variant {
    const char* name;
    double gain_before, gain_after;  // from 2.0123 s on
    double amplitude, noise;
  };
  const Variant variants[] = {
      {"inverted", -1, -1, 0.5, 0.005},      {"polarity flips at 2 s", 1, -1, 0.5, 0.005},
      {"drops 26 dB at 2 s", 1, 0.05, 0.5, 0.0005}, {"rises to near full scale", 0.5, 1.9, 0.5, 0.005},
      {"weak (−46 dBFS)", 1, 1, 0.005, 0.0002},
  };
  auto rng = Rng(3);
  for (const Variant& v : variants) {
    sim::SyncSignalOptions signal;
    signal.amplitude = v.amplitude;
    signal.noise_rms = v.noise;
    Code code = MakeCode(0.3, 4.0, {23, 59, 50, 0}, rng, signal);
    const auto change = static_cast<std::size_t>(2.0123 * kRate);
    for (std::size_t i = 0; i < code.channel.size(); ++i)
      code.channel[i] *= static_cast<float>(i < change ? v.gain_before : v.gain_after);
    const std::vector<LtcFrame> frames = Decode(code.channel);
    const double at = static_cast<double>(change);
    EXPECT_EQ(Check(code, frames, {{0, code.start}, {at, at + 1}}), "") << v.name;
    EXPECT_GE(frames.size(), 119u) << v.name;  // of 120, one touches the change
  }
}

TEST(SyncLtcDecode, GeneratorMutedOrRestartedMakesRuns) {
  // Code A from 10:00:00:00, hiss, code B restarted at 02:13:00:00, silence, then A's generator
  // unmuted: its timecode has run on with the audio, so its frames join A's run.
  auto rng = Rng(4);
  Code a = MakeCode(0.2, 1.5, {10, 0, 0, 0}, rng);
  Code b = MakeCode(2.5, 1.5, {2, 13, 0, 0}, rng);
  const double c_start_s = 5.0;
  Code c = MakeCode(c_start_s, 1.0, sim::SmpteTimecode{10, 0, 0, 0}.Plus(std::llround((c_start_s - 0.2) * kFps), kFps), rng);
  std::vector<float> channel = c.channel;
  for (std::size_t i = 0; i < a.channel.size() && i < static_cast<std::size_t>(2.0 * kRate); ++i) channel[i] = a.channel[i];
  const std::vector<float> hiss = Hiss(static_cast<std::size_t>(0.4 * kRate), 0.02, true, rng);
  for (std::size_t i = 0; i < hiss.size(); ++i) channel[static_cast<std::size_t>(2.0 * kRate) + i] = hiss[i];
  for (std::size_t i = static_cast<std::size_t>(2.4 * kRate); i < b.channel.size(); ++i) channel[i] = b.channel[i];
  const std::vector<LtcFrame> frames = Decode(channel);
  const std::vector<prep::LtcRun> runs = prep::GroupLtcRuns(frames, kRate, kFps);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].first_frame, a.first_number);  // A's first frame is decoded
  EXPECT_EQ(runs[0].last_frame, c.first_number + c.frames - 1);
  EXPECT_EQ(runs[1].first_frame, b.first_number);
  EXPECT_EQ(runs[1].last_frame, b.first_number + b.frames - 1);
  EXPECT_EQ(runs[0].frames.size() + runs[1].frames.size(), frames.size());
  EXPECT_EQ(runs[0].frames.size(), static_cast<std::size_t>(a.frames + c.frames));
}

// --- The stage on simulated sessions --------------------------------------------------------

struct Loaded {
  prep::SessionContext context;
  std::vector<std::unique_ptr<prep::PrepTake>> takes;
  std::vector<prep::PrepTake*> Pointers() const {
    std::vector<prep::PrepTake*> out;
    for (const auto& take : takes) out.push_back(take.get());
    return out;
  }
};

Loaded Load(const fs::path& dir) {
  Loaded loaded;
  loaded.context.session_dir = dir;
  loaded.context.info = core::SessionInfo::Load(dir / "session.json");
  for (const auto& entry : fs::directory_iterator(dir / "takes")) {
    auto take = std::make_unique<prep::PrepTake>();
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

void SimulateLtc(const fs::path& out, int sentences, std::vector<Emotion> emotions, sim::AudioMode audio,
                 std::uint64_t seed) {
  auto options = SmallSession(out, sentences, std::move(emotions), seed);
  options.max_drift_ppm = 20;
  options.audio = audio;
  options.sync = sim::SyncMode::kLtc;
  sim::Simulate(options);
}

// Fits the session; returns the worst |offset − truth| (s), or +∞ when the fit threw, and counts
// the takes within kMaxOffsetErrorS.
double FitAgainstTruth(Loaded& loaded, int& synced, std::string& error) {
  try {
    prep::FitSessionSync(loaded.context, loaded.Pointers(), {});
  } catch (const Error& e) {
    error = e.what();
    return INFINITY;
  }
  double worst = 0;
  for (const auto& take : loaded.takes) {
    const auto truth = ReadJson(loaded.context.session_dir / "truth" / take->id / "sync.json");
    const double e = take->audio_offset_s ? std::abs(*take->audio_offset_s - truth["offset_s"].get<double>()) : INFINITY;
    synced += e <= kMaxOffsetErrorS ? 1 : 0;
    worst = std::max(worst, e);
  }
  return worst;
}

TEST(SyncLtcStage, FiftySmallSessionsAllSynced) {
  const auto start = std::chrono::steady_clock::now();
  int takes = 0, synced = 0;
  double worst = 0;
  for (int k = 0; k < 50; ++k) {
    TempDir dir;
    std::vector<Emotion> emotions{core::kAllEmotions[static_cast<std::size_t>(k) % 7]};
    if (k % 3 == 0) emotions.push_back(core::kAllEmotions[static_cast<std::size_t>(k + 3) % 7]);
    const auto audio = k % 2 ? sim::AudioMode::kPerTake : sim::AudioMode::kSession;
    SimulateLtc(dir / "s", 1 + k % 2, emotions, audio, Seed() + 1000 + static_cast<std::uint64_t>(k));
    Loaded loaded = Load(dir / "s");
    takes += static_cast<int>(loaded.takes.size());
    std::string error;
    const double e = FitAgainstTruth(loaded, synced, error);
    EXPECT_LE(e, kMaxOffsetErrorS) << "session " << k << " (seed " << Seed() + 1000 + k << ") " << error;
    worst = std::max(worst, e);
  }
  EXPECT_EQ(synced, takes);
  std::cout << "LTC, 50 small sessions: " << synced << " / " << takes << " takes synced, worst offset error "
            << worst * 1e6 << " µs, "
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() << " s\n";
}

// Replaces the sync channel of `file` by `render(channel)` through the recorder chain.
void RewriteSync(const fs::path& file, const std::function<void(std::vector<float>&)>& render, std::mt19937_64& rng) {
  core::AudioTrack audio = io::ReadAudio(file);
  std::vector<float> sync(static_cast<std::size_t>(audio.frame_count()), 0.0f);
  render(sync);
  sim::ApplyRecorderChain(audio.rate_hz, {}, rng, sync);
  for (std::int64_t i = 0; i < audio.frame_count(); ++i) audio.samples(i, 1) = sync[static_cast<std::size_t>(i)];
  io::WriteAudio(audio, file, io::AudioEncoding::kFloat32);
}

TEST(SyncLtcStage, HissBetweenCapturesWhereTheGeneratorIsMuted) {
  // The session's LTC runs on but is only audible from 0.3 s before to 0.3 s after each capture;
  // in between (and before the first) there is hiss, so the code starts after hiss six times.
  TempDir dir;
  SimulateLtc(dir / "s", 3, {Emotion::kNeutral, Emotion::kSad}, sim::AudioMode::kSession, Seed() + 7);
  Loaded loaded = Load(dir / "s");
  const fs::path wav = dir / "s" / "audio" / "session.wav";
  core::AudioTrack audio = io::ReadAudio(wav);
  std::vector<bool> audible(static_cast<std::size_t>(audio.frame_count()), false);
  const double scale = 1 + 1e-6 * ReadJson(dir / "s" / "truth" / "session.json")["drift_ppm"].get<double>();
  for (const auto& take : loaded.takes) {
    const double offset = ReadJson(dir / "s" / "truth" / take->id / "sync.json")["offset_s"];
    const double end = offset + static_cast<double>(take->info.frames) / 60.0 * scale;
    for (auto i = static_cast<std::size_t>((offset - 0.3) * kRate); i < static_cast<std::size_t>((end + 0.3) * kRate); ++i)
      audible[i] = true;
  }
  auto rng = Rng(5);
  const std::vector<float> hiss = Hiss(audible.size(), 0.02, true, rng);
  for (std::size_t i = 0; i < audible.size(); ++i)
    if (!audible[i]) audio.samples(static_cast<std::int64_t>(i), 1) = hiss[i];
  io::WriteAudio(audio, wav, io::AudioEncoding::kFloat32);
  int synced = 0;
  std::string error;
  EXPECT_LE(FitAgainstTruth(loaded, synced, error), kMaxOffsetErrorS) << error;
  EXPECT_EQ(synced, 6);
}

TEST(SyncLtcStage, GeneratorRestartedForEachCapture) {
  // Record-run LTC: the generator runs only from 0.3 s before to 0.3 s after each capture and
  // resumes where it stopped, so timecode and tracker clock part at every pause; each take's
  // timecode is where its capture started in that code.
  TempDir dir;
  SimulateLtc(dir / "s", 2, {Emotion::kHappy, Emotion::kAngry}, sim::AudioMode::kSession, Seed() + 8);
  Loaded loaded = Load(dir / "s");
  const double drift = ReadJson(dir / "s" / "truth" / "session.json")["drift_ppm"].get<double>();
  const double scale = 1 + 1e-6 * drift;
  sim::SmpteTimecode next{1, 0, 0, 0};
  auto rng = Rng(6);
  RewriteSync(dir / "s" / "audio" / "session.wav", [&](std::vector<float>& sync) {
    for (const auto& take : loaded.takes) {
      const double offset = ReadJson(dir / "s" / "truth" / take->id / "sync.json")["offset_s"];
      const double seconds = static_cast<double>(take->info.frames) / 60.0 + 0.6;
      sim::SyncSignalOptions signal;
      sim::AddLtc(offset - 0.3 * scale, seconds, next, kRate, drift, signal, sync);
      take->info.timecode = next.Plus(9, kFps).ToString();  // 0.3 s in
      next = next.Plus(static_cast<std::int64_t>(std::ceil(seconds * kFps)), kFps);
    }
  }, rng);
  int synced = 0;
  std::string error;
  EXPECT_LE(FitAgainstTruth(loaded, synced, error), kMaxOffsetErrorS) << error;
  EXPECT_EQ(synced, 4);
}

}  // namespace
}  // namespace facecap::test
