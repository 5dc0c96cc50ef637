// The recorder against real process death: a child records continuously and is SIGKILLed mid-take,
// or hits RLIMIT_FSIZE ("disk full"); the parent then checks what the journal kept.
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <random>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "acquisition/recorder/journal.h"
#include "acquisition/recorder/recorder.h"
#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/c3d.h"
#include "core/take_info.h"
#include "core/io/file_util.h"
#include "tests/test_support.h"

namespace facecap::acq {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr int kMarkers = 4;

StreamDescription Description() {
  StreamDescription d;
  d.rate_hz = 200.0;
  for (int m = 0; m < kMarkers; ++m) d.marker_names.push_back("M" + std::to_string(m + 1));
  return d;
}

TakeInfo Info() {
  TakeInfo info;
  info.take_id = "s001-neutral-1";
  info.sentence_id = "s001";
  info.emotion = "neutral";
  info.take_number = 1;
  return info;
}

// Frame n's values follow from the seed and n alone, so the parent can check what the child sent.
Frame FrameFor(std::uint64_t seed, std::uint32_t n) {
  std::mt19937_64 rng(seed * 1000003u + n);
  std::uniform_real_distribution<float> coord(-300.0f, 300.0f);
  Frame f;
  f.frame_number = n;
  f.timestamp_us = static_cast<std::int64_t>(n) * 5000;
  for (int k = 0; k < 3 * kMarkers; ++k) f.positions.push_back(coord(rng));
  f.residuals.assign(kMarkers, 0.25f);
  return f;
}

void ExpectRowsMatch(const core::Take& take, std::uint64_t seed, std::int64_t rows) {
  ASSERT_GE(take.frame_count(), rows);
  for (std::int64_t r = 0; r < rows; ++r) {
    const Frame f = FrameFor(seed, static_cast<std::uint32_t>(r + 1));
    for (int k = 0; k < 3 * kMarkers; ++k)
      ASSERT_EQ(take.positions(r, k), f.positions[static_cast<std::size_t>(k)]) << "row " << r << " value " << k;
  }
}

// Waits (bounded) for the child to end; kills it when it overstays.
int WaitForChild(pid_t pid, std::chrono::seconds limit) {
  const auto deadline = Clock::now() + limit;
  int status = 0;
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (Clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      ADD_FAILURE() << "child did not finish within " << limit.count() << " s";
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return status;
}

// Child of the kill test: records until killed, reporting over `fd` every increase of the frames
// known to be fdatasync'd. Never returns.
[[noreturn]] void RecordUntilKilled(const fs::path& session, int fd, std::uint64_t seed) {
  try {
    RecorderOptions options;
    options.journal.flush_interval_ms = 50;
    options.update_catalog = false;
    TakeRecorder recorder(options);
    recorder.Begin(session, Info(), Description());
    std::uint64_t reported = 0;
    const auto deadline = Clock::now() + std::chrono::seconds(30);  // a forgotten child still ends
    for (std::uint32_t n = 1; Clock::now() < deadline; ++n) {
      recorder.Add(FrameFor(seed, n));
      const std::uint64_t durable = recorder.durable_frames();
      if (durable != reported) {
        if (::write(fd, &durable, sizeof durable) != static_cast<ssize_t>(sizeof durable)) ::_exit(5);
        reported = durable;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(300));
    }
    ::_exit(3);
  } catch (...) {
    ::_exit(4);
  }
}

TEST(RecorderCrashTest, SigkillMidTakeLosesNoSyncedFrame) {
  test::TempDir session;
  const std::uint64_t seed = test::Seed();
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::close(fds[0]);
    RecordUntilKilled(session.path(), fds[1], seed);
  }
  ::close(fds[1]);
  // Let several flushes complete, then kill without warning.
  std::uint64_t last = 0;
  int reports = 0;
  const auto deadline = Clock::now() + std::chrono::seconds(20);
  while ((reports < 4 || last < 300) && Clock::now() < deadline) {
    pollfd p{fds[0], POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    std::uint64_t value = 0;
    if (::read(fds[0], &value, sizeof value) != static_cast<ssize_t>(sizeof value)) break;
    last = value;
    ++reports;
  }
  // Kill at a seeded moment within a flush interval, so it may land mid-write or mid-fdatasync.
  std::this_thread::sleep_for(std::chrono::microseconds(test::Rng(1)() % 60000));
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "child ended early, status " << status;
  for (std::uint64_t value = 0; ::read(fds[0], &value, sizeof value) == static_cast<ssize_t>(sizeof value);) last = value;
  ::close(fds[0]);
  ASSERT_GE(reports, 4) << "the child reported too few syncs";

  const RecoverySummary summary = RecoverSession(session.path());
  ASSERT_EQ(summary.takes.size(), 1u) << (summary.failures.empty() ? "" : summary.failures.front());
  const TakeSummary& take = summary.takes[0];
  EXPECT_TRUE(take.recovered);
  EXPECT_FALSE(take.journal_closed);
  EXPECT_GE(take.frames_received, static_cast<std::int64_t>(last)) << "frames reported durable were lost";
  EXPECT_EQ(take.dropped_frames, 0);
  const fs::path take_dir = session / "takes" / Info().take_id;
  const core::Take markers = io::ReadC3d(take_dir / "markers.c3d");
  EXPECT_EQ(markers.frame_count(), take.frames_received);
  ExpectRowsMatch(markers, seed, take.frames_received);
  const auto json = nlohmann::json::parse(io::ReadFileBytes(take_dir / "take.json"));
  EXPECT_EQ(json["recovered"], true);
  EXPECT_EQ(json["frames"], take.frames_received);
  RecordProperty("durable_reported", std::to_string(last));
  RecordProperty("recovered", std::to_string(take.frames_received));
}

constexpr int kAudioRate = 48000;
constexpr int kAudioBlock = 240;  // 5 ms, stereo

// Audio block k of the child's stream: samples from the seed and k alone.
AudioBlock AudioFor(std::uint64_t seed, std::uint64_t k) {
  std::mt19937_64 rng(seed * 7919u + k);
  std::uniform_real_distribution<float> value(-1.0f, 1.0f);
  AudioBlock block;
  block.first_sample = k * kAudioBlock;
  block.host_ns = static_cast<std::int64_t>(k) * 5'000'000;
  block.channels = 2;
  block.samples.resize(2 * kAudioBlock);
  for (float& v : block.samples) v = value(rng);
  return block;
}

// Child of the audio kill test: frames at 200 Hz and audio blocks every 5 ms into one take,
// reporting (durable frames, durable audio samples) over `fd` on every change. Never returns.
[[noreturn]] void RecordWithAudioUntilKilled(const fs::path& session, int fd, std::uint64_t seed) {
  try {
    RecorderOptions options;
    options.journal.flush_interval_ms = 50;
    options.update_catalog = false;
    TakeRecorder recorder(options);
    JournalAudio audio;
    audio.format.rate_hz = kAudioRate;
    audio.format.channels = 2;
    audio.source = "pulse://crash-test";
    recorder.Begin(session, Info(), Description(), audio);
    std::uint64_t reported_frames = 0, reported_audio = 0;
    const auto deadline = Clock::now() + std::chrono::seconds(30);
    for (std::uint32_t n = 1; Clock::now() < deadline; ++n) {
      recorder.Add(FrameFor(seed, n));
      recorder.AddAudio(AudioFor(seed, n - 1));
      const std::uint64_t frames = recorder.durable_frames(), samples = recorder.durable_audio_samples();
      if (frames != reported_frames || samples != reported_audio) {
        const std::uint64_t report[2] = {frames, samples};
        if (::write(fd, report, sizeof report) != static_cast<ssize_t>(sizeof report)) ::_exit(5);
        reported_frames = frames;
        reported_audio = samples;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(300));
    }
    ::_exit(3);
  } catch (...) {
    ::_exit(4);
  }
}

// SIGKILL during a take with audio: recovery restores the markers and the audio up to the last
// fdatasync, sample for sample.
TEST(RecorderCrashTest, SigkillMidTakeWithAudioLosesNoSyncedSample) {
  test::TempDir session;
  const std::uint64_t seed = test::Seed() + 2;
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::close(fds[0]);
    RecordWithAudioUntilKilled(session.path(), fds[1], seed);
  }
  ::close(fds[1]);
  std::uint64_t durable[2] = {0, 0};
  int reports = 0;
  const auto deadline = Clock::now() + std::chrono::seconds(20);
  while ((reports < 4 || durable[1] < 20000) && Clock::now() < deadline) {
    pollfd p{fds[0], POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    if (::read(fds[0], durable, sizeof durable) != static_cast<ssize_t>(sizeof durable)) break;
    ++reports;
  }
  std::this_thread::sleep_for(std::chrono::microseconds(test::Rng(2)() % 60000));
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "child ended early, status " << status;
  for (std::uint64_t value[2]; ::read(fds[0], value, sizeof value) == static_cast<ssize_t>(sizeof value);)
    durable[0] = value[0], durable[1] = value[1];
  ::close(fds[0]);
  ASSERT_GE(reports, 4) << "the child reported too few syncs";

  const RecoverySummary summary = RecoverSession(session.path());
  ASSERT_EQ(summary.takes.size(), 1u) << (summary.failures.empty() ? "" : summary.failures.front());
  const TakeSummary& take = summary.takes[0];
  EXPECT_GE(take.frames_received, static_cast<std::int64_t>(durable[0])) << "frames reported durable were lost";
  EXPECT_GE(take.audio_samples, static_cast<std::int64_t>(durable[1])) << "audio reported durable was lost";
  const fs::path take_dir = session / "takes" / Info().take_id;
  ExpectRowsMatch(io::ReadC3d(take_dir / "markers.c3d"), seed, take.frames_received);
  const core::AudioTrack audio = io::ReadAudio(take_dir / kTakeRecordingFileName);
  ASSERT_EQ(audio.frame_count(), take.audio_samples);
  for (std::int64_t s = 0; s < audio.frame_count(); ++s) {
    const AudioBlock block = AudioFor(seed, static_cast<std::uint64_t>(s / kAudioBlock));
    for (int c = 0; c < 2; ++c)
      ASSERT_EQ(audio.samples(s, c), block.samples[static_cast<std::size_t>((s % kAudioBlock) * 2 + c)]) << "sample " << s;
  }
  const core::TakeInfo info = core::TakeInfo::Load(take_dir / "take.json");
  EXPECT_EQ(info.audio_file, "takes/" + Info().take_id + "/recording.wav");
  EXPECT_TRUE(info.recording && info.recording->recovered);
  RecordProperty("durable_audio_reported", std::to_string(durable[1]));
  RecordProperty("audio_recovered", std::to_string(take.audio_samples));
}

TEST(RecorderCrashTest, FullDiskIsACleanErrorAndTheJournalStaysReadable) {
  test::TempDir session;
  const std::uint64_t seed = test::Seed() + 1;
  constexpr rlim_t kLimit = 48 * 1024;
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::close(fds[0]);
    const rlimit limit{kLimit, kLimit};
    if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) ::_exit(6);
    try {
      RecorderOptions options;
      options.journal.flush_interval_ms = 10;
      options.update_catalog = false;
      TakeRecorder recorder(options);
      recorder.Begin(session.path(), Info(), Description());
      const auto deadline = Clock::now() + std::chrono::seconds(20);
      for (std::uint32_t n = 1; Clock::now() < deadline; ++n) {
        recorder.Add(FrameFor(seed, n));
        std::this_thread::sleep_for(std::chrono::microseconds(20));
      }
      ::_exit(2);  // the limit was never hit
    } catch (const IoError& e) {
      const std::string message = e.what();
      if (::write(fds[1], message.data(), message.size()) < 0) ::_exit(5);
      ::_exit(0);
    } catch (...) {
      ::_exit(3);
    }
  }
  ::close(fds[1]);
  const int status = WaitForChild(pid, std::chrono::seconds(30));
  std::string message;
  char buffer[512];
  for (ssize_t n; (n = ::read(fds[0], buffer, sizeof buffer)) > 0;) message.append(buffer, static_cast<std::size_t>(n));
  ::close(fds[0]);
  ASSERT_FALSE(WIFSIGNALED(status)) << "child killed by signal " << WTERMSIG(status) << " (SIGXFSZ is " << SIGXFSZ << ")";
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0) << "2: limit never hit, 3: wrong exception, 6: setrlimit failed";
  EXPECT_NE(message.find("take stopped"), std::string::npos) << message;
  EXPECT_NE(message.find("File too large"), std::string::npos) << message;
  EXPECT_NE(message.find("intact up to its last complete record"), std::string::npos) << message;

  const fs::path take_dir = session / "takes" / Info().take_id;
  const fs::path journal = take_dir / kJournalFileName;
  EXPECT_LE(fs::file_size(journal), kLimit);
  const JournalContents contents = ReadJournal(journal);
  ASSERT_GT(contents.frames.size(), 10u);
  EXPECT_FALSE(contents.closed);
  for (std::size_t i = 0; i < contents.frames.size(); ++i)
    ASSERT_EQ(contents.frames[i].positions, FrameFor(seed, static_cast<std::uint32_t>(i + 1)).positions) << i;

  // With room again, recovery finalises every complete record.
  const RecoverySummary summary = RecoverSession(session.path());
  ASSERT_EQ(summary.takes.size(), 1u) << (summary.failures.empty() ? "" : summary.failures.front());
  EXPECT_EQ(summary.takes[0].frames_received, static_cast<std::int64_t>(contents.frames.size()));
  ExpectRowsMatch(io::ReadC3d(take_dir / "markers.c3d"), seed, summary.takes[0].frames_received);
}

}  // namespace
}  // namespace facecap::acq
