// The recording workflow (acq::RecordingSession) on its own: markers from a replayed file, audio
// from a private PulseAudio daemon's monitor while a thread plays a steady seeded signal into its
// sink. A take keeps the audio from before its first frame (pre-roll) to after its last
// (post-roll), the audio it keeps is what was played, max_frames ends it, StopTake ends it, and a
// start the source refuses records nothing.
#include <atomic>
#include <chrono>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "acquisition/audio/audio_source.h"
#include "acquisition/audio/pulse_server.h"
#include "acquisition/recorder/recording_session.h"
#include "core/io/audio_file.h"
#include "core/io/c3d.h"
#include "core/take_info.h"
#include "tests/test_support.h"

namespace facecap::acq {
namespace {

namespace fs = std::filesystem;

// A 30-s marker file at 60 Hz (two markers on a slow circle) for replay:// at real time.
fs::path MarkerFile(const fs::path& dir) {
  core::Take take({"A", "B"}, 1800, 60.0);
  for (std::int64_t f = 0; f < take.frame_count(); ++f)
    for (int m = 0; m < 2; ++m) {
      take.Position(f, m) = Eigen::Vector3f(100.0f * m + static_cast<float>(f) * 0.1f, 2.0f, 3.0f);
      take.flags(f, m) = core::kMeasured;
    }
  const fs::path file = dir / "markers.c3d";
  io::WriteC3d(take, file);
  return file;
}

// Plays seeded noise (never silent, so every recorded block is signal) into the sink until stopped.
class SignalPlayer {
 public:
  SignalPlayer(const PrivatePulseServer& server, std::uint64_t seed) {
    AudioSinkOptions options;
    options.server = server.server();
    sink_ = OpenAudioSink(server.sink_url(), AudioFormat{}, options);
    thread_ = std::thread([this, seed] {
      std::mt19937_64 rng(seed);
      std::uniform_real_distribution<float> value(0.1f, 0.5f);
      std::vector<float> chunk(2 * 480);
      try {
        while (!stop_) {
          for (float& v : chunk) v = value(rng);
          sink_->Write(chunk);
        }
      } catch (const std::exception&) {
      }
    });
  }
  ~SignalPlayer() {
    stop_ = true;
    thread_.join();
  }

 private:
  std::unique_ptr<AudioSink> sink_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

struct Fixture {
  test::TempDir dir;
  PrivatePulseServer server;
  SignalPlayer player{server, test::Seed()};
  RecordingWaiter waiter;
  std::unique_ptr<RecordingSession> session;

  explicit Fixture(const std::string& source_suffix = "?speed=1") {
    RecordingOptions options;
    options.source_url = "replay://" + MarkerFile(dir.path()).string() + source_suffix;
    options.audio_url = server.monitor_url();
    options.audio.server = server.server();
    options.recorder.update_catalog = false;
    session = std::make_unique<RecordingSession>(dir / "session", options, waiter.Callbacks());
    session->Start();
  }
  // Until the audio input has delivered `seconds` of audio (so the pre-roll ring holds them).
  bool WaitForAudio(double seconds) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < deadline) {
      const RecordingStatus status = waiter.status();
      if (status.audio && static_cast<double>(status.audio->samples_received) >= seconds * 48000) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
  TakeRequest Request(const std::string& id) {
    TakeRequest request;
    request.info.take_id = id;
    request.info.sentence_id = "s001";
    request.info.emotion = "neutral";
    request.info.take_number = 1;
    return request;
  }
};

TEST(RecordingSession, ATakeKeepsAudioFromBeforeItsFirstFrameToAfterItsLast) {
  Fixture f;
  ASSERT_TRUE(f.waiter.WaitForStream(std::chrono::seconds(15)));
  ASSERT_TRUE(f.WaitForAudio(1.0));
  TakeRequest request = f.Request("s001-neutral-1");
  request.max_frames = 90;  // 1.5 s
  f.waiter.ExpectTake();
  f.session->StartTake(request);
  const RecordingWaiter::Outcome outcome = f.waiter.WaitForTake(*f.session, std::chrono::seconds(30));
  ASSERT_TRUE(outcome.done);
  ASSERT_TRUE(outcome.finished) << (outcome.errors.empty() ? "" : outcome.errors.front());
  const TakeSummary& summary = *outcome.finished;
  EXPECT_EQ(summary.rows, 90);
  ASSERT_TRUE(summary.audio_offset_estimate_s);
  // Frame 0 lies a pre-roll into the recording (0.25 s by default; the ring held more) …
  EXPECT_GT(*summary.audio_offset_estimate_s, 0.2);
  EXPECT_LT(*summary.audio_offset_estimate_s, 0.35);
  // … and the recording runs a post-roll past the last frame.
  const double audio_s = static_cast<double>(summary.audio_samples) / 48000;
  EXPECT_GT(audio_s - *summary.audio_offset_estimate_s - 1.5, 0.15) << audio_s;
  const core::TakeInfo info = core::TakeInfo::Load(summary.take_dir / "take.json");
  ASSERT_EQ(info.audio_file, "takes/s001-neutral-1/recording.wav");
  const core::AudioTrack audio = io::ReadAudio(summary.take_dir / kTakeRecordingFileName);
  ASSERT_EQ(audio.frame_count(), summary.audio_samples);
  // Every sample is the played signal (0.1–0.5), none a hole: no block was lost or misplaced.
  EXPECT_GT(audio.samples.minCoeff(), 0.099f);
  EXPECT_LT(audio.samples.maxCoeff(), 0.501f);
  EXPECT_TRUE(summary.warnings.empty()) << summary.warnings.front();
}

TEST(RecordingSession, StopTakeEndsItAndARefusedDrivenStartRecordsNothing) {
  Fixture f;
  ASSERT_TRUE(f.waiter.WaitForStream(std::chrono::seconds(15)));
  // A replayed file takes no capture commands: a driven take is refused before a folder exists.
  TakeRequest driven = f.Request("s001-neutral-1");
  driven.drive_capture = true;
  f.waiter.ExpectTake();
  f.session->StartTake(driven);
  RecordingWaiter::Outcome outcome = f.waiter.WaitForTake(*f.session, std::chrono::seconds(10));
  ASSERT_TRUE(outcome.done);
  EXPECT_FALSE(outcome.finished);
  ASSERT_EQ(outcome.errors.size(), 1u);
  EXPECT_NE(outcome.errors[0].find("refused to start a capture"), std::string::npos) << outcome.errors[0];
  EXPECT_FALSE(fs::exists(f.dir / "session" / "takes" / "s001-neutral-1"));

  // An open-ended take runs until StopTake.
  f.waiter.ExpectTake();
  f.session->StartTake(f.Request("s001-neutral-2"));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (f.waiter.status().take_frames < 30 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_GE(f.waiter.status().take_frames, 30u);
  f.session->StopTake();
  outcome = f.waiter.WaitForTake(*f.session, std::chrono::seconds(20));
  ASSERT_TRUE(outcome.done && outcome.finished);
  EXPECT_GE(outcome.finished->rows, 30);
  EXPECT_LT(outcome.finished->rows, 1800);  // it ended well before the file did
  EXPECT_GT(outcome.finished->audio_samples, 0);
}

}  // namespace
}  // namespace facecap::acq
