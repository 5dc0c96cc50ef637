// Journal format (round trip, torn tails, corruption, lying lengths) and TakeRecorder end to end.
#include <algorithm>
#include <iterator>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "acquisition/catalog/catalog.h"
#include "acquisition/recorder/journal.h"
#include "acquisition/recorder/recorder.h"
#include "core/error.h"
#include "core/io/c3d.h"
#include "core/io/file_util.h"
#include "tests/test_support.h"

namespace facecap::acq {
namespace {

namespace fs = std::filesystem;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

StreamDescription Description(int markers, int analog_channels = 0) {
  StreamDescription d;
  d.rate_hz = 100.0;
  for (int m = 0; m < markers; ++m) d.marker_names.push_back("M" + std::to_string(m + 1));
  for (int c = 0; c < analog_channels; ++c) d.analog.push_back({"ch" + std::to_string(c + 1), "V", 200.0, 1});
  return d;
}

// A frame with every field populated from the seeded generator (NaN where a marker is missing).
Frame RandomFrame(std::mt19937_64& rng, std::uint32_t number, int markers, int analog_channels) {
  std::uniform_real_distribution<float> coord(-500.0f, 500.0f);
  Frame f;
  f.frame_number = number;
  f.timestamp_us = static_cast<std::int64_t>(number) * 10'000 + 7;
  f.received_ns = static_cast<std::int64_t>(rng() >> 2);
  for (int m = 0; m < markers; ++m) {
    const bool missing = rng() % 7 == 0;
    for (int k = 0; k < 3; ++k) f.positions.push_back(missing ? kNaN : coord(rng));
    f.residuals.push_back(missing ? -1.0f : coord(rng) * 1e-3f);
  }
  for (std::uint32_t u = 0; u < rng() % 3; ++u) f.unlabelled.push_back({coord(rng), coord(rng), coord(rng), 0.5f, u + 40});
  if (analog_channels > 0) {
    AnalogBlock block{1, (number - 10) * 2, static_cast<std::uint32_t>(analog_channels), 2, {}};
    for (int s = 0; s < 2 * analog_channels; ++s) block.samples.push_back(coord(rng) * 1e-2f);
    f.analog.push_back(block);
  }
  f.timecodes.push_back(Timecode::Smpte(10, 20, 30, static_cast<int>(number % 30)));
  return f;
}

bool SameBits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), 4 * a.size()) == 0);
}

void ExpectSameFrame(const Frame& a, const Frame& b) {
  EXPECT_EQ(a.frame_number, b.frame_number);
  EXPECT_EQ(a.timestamp_us, b.timestamp_us);
  EXPECT_EQ(a.received_ns, b.received_ns);
  EXPECT_TRUE(SameBits(a.positions, b.positions));
  EXPECT_TRUE(SameBits(a.residuals, b.residuals));
  ASSERT_EQ(a.unlabelled.size(), b.unlabelled.size());
  for (std::size_t i = 0; i < a.unlabelled.size(); ++i) {
    EXPECT_EQ(std::memcmp(&a.unlabelled[i], &b.unlabelled[i], sizeof(UnlabelledPoint)), 0);
  }
  ASSERT_EQ(a.analog.size(), b.analog.size());
  for (std::size_t i = 0; i < a.analog.size(); ++i) {
    EXPECT_EQ(a.analog[i].device_id, b.analog[i].device_id);
    EXPECT_EQ(a.analog[i].first_sample, b.analog[i].first_sample);
    EXPECT_EQ(a.analog[i].channel_count, b.analog[i].channel_count);
    EXPECT_EQ(a.analog[i].samples_per_channel, b.analog[i].samples_per_channel);
    EXPECT_TRUE(SameBits(a.analog[i].samples, b.analog[i].samples));
  }
  ASSERT_EQ(a.timecodes.size(), b.timecodes.size());
  for (std::size_t i = 0; i < a.timecodes.size(); ++i) {
    EXPECT_EQ(a.timecodes[i].kind, b.timecodes[i].kind);
    EXPECT_EQ(a.timecodes[i].hi, b.timecodes[i].hi);
    EXPECT_EQ(a.timecodes[i].lo, b.timecodes[i].lo);
  }
}

// Writes `count` frames, flushing after each so the test knows where every record starts.
struct WrittenJournal {
  std::vector<Frame> frames;
  std::vector<std::uint64_t> record_offsets;  // start of frame record i
  std::string bytes;
};

WrittenJournal WriteFrames(const fs::path& path, int count, bool close, std::uint64_t salt) {
  auto rng = test::Rng(salt);
  WrittenJournal out;
  JournalWriter writer(path, Description(4, 2), {{"take_id", "t"}});
  for (int i = 0; i < count; ++i) {
    out.record_offsets.push_back(fs::file_size(path));
    out.frames.push_back(RandomFrame(rng, static_cast<std::uint32_t>(10 + i), 4, 2));
    writer.Append(out.frames.back());
    writer.Flush();
  }
  if (close) writer.Close();
  else writer.Flush();
  out.bytes = io::ReadFileBytes(path);
  return out;
}

void PutU32At(std::string& bytes, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) bytes[at + static_cast<std::size_t>(i)] = static_cast<char>(v >> (8 * i));
}

TEST(JournalTest, Crc32cMatchesTheStandardCheckValue) {
  EXPECT_EQ(Crc32c("123456789"), 0xE3069283u);
  EXPECT_EQ(Crc32c("6789", Crc32c("12345")), 0xE3069283u);  // chaining
}

TEST(JournalTest, RoundTripIsBitExact) {
  test::TempDir dir;
  const fs::path path = dir / kJournalFileName;
  auto rng = test::Rng(1);
  std::vector<Frame> frames;
  SourceEvent event{SourceEvent::Kind::kConnectionLost, "link down: ÅÄÖ", 123456789};
  {
    JournalWriter writer(path, Description(5, 2), {{"take_id", "s001-happy-1"}, {"take_number", 1}});
    for (std::uint32_t i = 0; i < 50; ++i) {
      frames.push_back(RandomFrame(rng, 10 + i, 5, 2));
      writer.Append(frames.back());
      if (i == 20) writer.AppendEvent(event);
    }
    EXPECT_FALSE(JournalIsClosed(path));
    EXPECT_TRUE(JournalIsInUse(path));
    writer.Close();
    EXPECT_EQ(writer.durable_frames(), 50u);
  }
  EXPECT_FALSE(JournalIsInUse(path));
  EXPECT_TRUE(JournalIsClosed(path));
  const JournalContents read = ReadJournal(path);
  EXPECT_TRUE(read.closed);
  EXPECT_EQ(read.stop_reason, "");
  EXPECT_EQ(read.valid_bytes, read.file_bytes);
  EXPECT_EQ(read.metadata.at("take_id"), "s001-happy-1");
  EXPECT_EQ(read.description.rate_hz, 100.0);
  EXPECT_EQ(read.description.marker_names, Description(5).marker_names);
  ASSERT_EQ(read.description.analog.size(), 2u);
  EXPECT_EQ(read.description.analog[1].name, "ch2");
  EXPECT_EQ(read.description.analog[1].unit, "V");
  EXPECT_EQ(read.description.analog[1].rate_hz, 200.0);
  ASSERT_EQ(read.frames.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) ExpectSameFrame(read.frames[i], frames[i]);
  ASSERT_EQ(read.events.size(), 1u);
  EXPECT_EQ(read.events[0].kind, event.kind);
  EXPECT_EQ(read.events[0].text, event.text);
  EXPECT_EQ(read.events[0].received_ns, event.received_ns);
}

TEST(JournalTest, TornTailAtEveryByteOfTheLastRecordKeepsTheCompleteOnes) {
  test::TempDir dir;
  const WrittenJournal written = WriteFrames(dir / kJournalFileName, 6, /*close=*/false, 2);
  const std::size_t last = written.record_offsets.back();
  for (std::size_t cut = last; cut < written.bytes.size(); ++cut) {
    const JournalContents read = ParseJournal(std::string_view(written.bytes).substr(0, cut), "torn");
    ASSERT_EQ(read.frames.size(), 5u) << "cut at " << cut;
    EXPECT_EQ(read.valid_bytes, last);
    EXPECT_FALSE(read.closed);
    if (cut == last) EXPECT_EQ(read.stop_reason, "");
    else EXPECT_NE(read.stop_reason.find("at byte " + std::to_string(last)), std::string::npos) << read.stop_reason;
    for (std::size_t i = 0; i < 5; ++i) ExpectSameFrame(read.frames[i], written.frames[i]);
  }
  EXPECT_EQ(ParseJournal(written.bytes, "whole").frames.size(), 6u);
}

TEST(JournalTest, FlippedBitCostsOnlyThatRecord) {
  test::TempDir dir;
  const WrittenJournal written = WriteFrames(dir / kJournalFileName, 8, /*close=*/true, 3);
  auto rng = test::Rng(4);
  for (std::size_t record = 0; record < written.frames.size(); ++record) {
    const std::size_t begin = written.record_offsets[record];
    const std::size_t end = record + 1 < written.frames.size() ? written.record_offsets[record + 1] : begin + 100;
    std::string bytes = written.bytes;
    const std::size_t at = begin + rng() % (end - begin);
    bytes[at] = static_cast<char>(bytes[at] ^ (1 << (rng() % 8)));
    const JournalContents read = ParseJournal(bytes, "flipped");
    EXPECT_EQ(read.frames.size(), written.frames.size() - 1) << "bit flipped at byte " << at;
    ASSERT_EQ(read.skipped.size(), 1u) << read.stop_reason;
    EXPECT_EQ(read.skipped[0].begin, begin);
    EXPECT_TRUE(read.closed);
    EXPECT_NE(read.stop_reason.find(std::to_string(begin)), std::string::npos) << read.stop_reason;
  }
  // A damaged header is not silently accepted: it is rebuilt from its copy, and says so.
  std::string bytes = written.bytes;
  bytes[20] = static_cast<char>(bytes[20] ^ 0x10);
  const JournalContents repaired = ParseJournal(bytes, "header");
  EXPECT_EQ(repaired.frames.size(), written.frames.size());
  EXPECT_NE(repaired.header_repair.find("copy"), std::string::npos) << repaired.header_repair;
  EXPECT_THROW(ParseJournal(std::string_view(written.bytes).substr(0, 10), "short"), FormatError);
}

TEST(JournalTest, LyingLengthsAreBoundedAndCostOnlyTheirRecord) {
  test::TempDir dir;
  const WrittenJournal written = WriteFrames(dir / kJournalFileName, 4, /*close=*/true, 5);
  const std::size_t at = written.record_offsets[2];
  {  // huge length: refused by the cap before anything is allocated
    std::string bytes = written.bytes;
    PutU32At(bytes, at + 4, 0xFFFFFFF0u);
    const JournalContents read = ParseJournal(bytes, "huge");
    EXPECT_EQ(read.frames.size(), 3u);
    EXPECT_NE(read.stop_reason.find("exceeds the limit"), std::string::npos) << read.stop_reason;
  }
  {  // below the cap but past the end of the file: torn
    std::string bytes = written.bytes;
    PutU32At(bytes, at + 4, static_cast<std::uint32_t>(bytes.size()));
    const JournalContents read = ParseJournal(bytes, "past end");
    EXPECT_EQ(read.frames.size(), 3u);
    EXPECT_NE(read.stop_reason.find("runs past the end"), std::string::npos) << read.stop_reason;
  }
  {  // an inner count that lies, inside a record whose checksum was recomputed to match
    std::string bytes = written.bytes;
    const std::uint32_t length = static_cast<std::uint32_t>(written.record_offsets[3] - at - 12);
    PutU32At(bytes, at + 8 + 20, 0x7FFFFFFFu);  // the positions count
    PutU32At(bytes, at + 8 + length, Crc32c(std::string_view(bytes).substr(at, 8 + length)));
    const JournalContents read = ParseJournal(bytes, "inner");
    EXPECT_EQ(read.frames.size(), 3u);
    EXPECT_NE(read.stop_reason.find("does not parse"), std::string::npos) << read.stop_reason;
  }
}

TEST(JournalTest, ExistingFileIsNeverOverwritten) {
  test::TempDir dir;
  const fs::path path = dir / kJournalFileName;
  WriteFrames(path, 2, true, 6);
  const std::string before = io::ReadFileBytes(path);
  try {
    JournalWriter again(path, Description(4), {});
    FAIL() << "opened an existing journal";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("never overwritten"), std::string::npos) << e.what();
  }
  EXPECT_EQ(io::ReadFileBytes(path), before);
}

TEST(JournalTest, BufferedFramesReachTheDiskWithinTheFlushInterval) {
  test::TempDir dir;
  const fs::path path = dir / kJournalFileName;
  JournalOptions options;
  options.flush_interval_ms = 30;
  JournalWriter writer(path, Description(2), {}, options);
  auto rng = test::Rng(7);
  writer.Append(RandomFrame(rng, 1, 2, 0));
  // No further calls: only the flusher thread can put the frame on disk.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (writer.durable_frames() < 1 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_EQ(writer.durable_frames(), 1u);
  EXPECT_EQ(ReadJournal(path).frames.size(), 1u);
  JournalOptions bad;
  bad.flush_interval_ms = 0;
  EXPECT_THROW(bad.Check(), OptionsError);
}

// Recorder ----------------------------------------------------------------------------------------

TakeInfo Info(const std::string& id) {
  TakeInfo info;
  info.take_id = id;
  info.sentence_id = "s001";
  info.text = "Hej på dig";
  info.emotion = "happy";
  info.take_number = 1;
  info.audio_file = "audio/session.wav";
  info.timecode_fps = 30;
  return info;
}

TEST(RecorderTest, EndToEndWithAGapAnalogTakeJsonAndCatalog) {
  test::TempDir session;
  auto rng = test::Rng(10);
  TakeRecorder recorder;
  recorder.Begin(session.path(), Info("s001-happy-1"), Description(3, 2));
  std::vector<Frame> sent;
  for (std::uint32_t n = 10; n < 30; ++n) {
    if (n == 13 || n == 14) continue;  // dropped by the tracker
    Frame f = RandomFrame(rng, n, 3, 2);
    // Every marker present except M1 in frames 20–22 (one occlusion); values exact in float.
    for (std::size_t k = 0; k < f.positions.size(); ++k)
      f.positions[k] = k < 3 && n >= 20 && n < 23 ? kNaN : 1.0f * n + 0.25f * static_cast<float>(k);
    f.received_ns = 1'000'000'000 + static_cast<std::int64_t>(n - 10) * 10'000'000;
    sent.push_back(f);
    recorder.Add(f);
    if (n == 15) recorder.AddEvent({SourceEvent::Kind::kOther, "marker swap?", f.received_ns + 1'000'000});
  }
  const TakeSummary summary = recorder.Finish();
  EXPECT_FALSE(recorder.recording());
  EXPECT_EQ(summary.frames_received, 18);
  EXPECT_EQ(summary.rows, 20);
  EXPECT_EQ(summary.dropped_frames, 2);
  EXPECT_TRUE(summary.journal_closed);
  EXPECT_FALSE(summary.recovered);
  EXPECT_TRUE(summary.warnings.empty()) << summary.warnings.front();

  const fs::path take_dir = session / "takes" / "s001-happy-1";
  const core::Take take = io::ReadC3d(take_dir / "markers.c3d");
  ASSERT_EQ(take.frame_count(), 20);
  EXPECT_EQ(take.first_frame, 1);
  EXPECT_EQ(take.rate_hz, 100.0);
  ASSERT_EQ(take.marker_count(), 3);
  for (const Frame& f : sent) {
    const std::int64_t r = f.frame_number - 10;
    for (int m = 0; m < 3; ++m)
      for (int k = 0; k < 3; ++k) {
        const float expected = f.positions[static_cast<std::size_t>(3 * m + k)];
        const float got = take.positions(r, 3 * m + k);
        if (std::isnan(expected)) EXPECT_TRUE(std::isnan(got));
        else EXPECT_EQ(got, expected) << "row " << r << " marker " << m;
      }
  }
  for (int m = 0; m < 3; ++m) {
    EXPECT_FALSE(take.IsPresent(3, m));
    EXPECT_FALSE(take.IsPresent(4, m));
  }
  ASSERT_EQ(take.analog.size(), 2u);
  ASSERT_EQ(take.analog[0].samples.size(), 40u);
  EXPECT_EQ(take.analog[1].name, "ch2");
  for (const Frame& f : sent) {
    const std::size_t at = 2 * (f.frame_number - 10);
    for (std::size_t c = 0; c < 2; ++c)
      for (std::size_t s = 0; s < 2; ++s) EXPECT_EQ(take.analog[c].samples[at + s], f.analog[0].samples[2 * c + s]);
  }
  EXPECT_TRUE(std::isnan(take.analog[0].samples[6]));  // the dropped rows' analog is missing, not shifted
  EXPECT_TRUE(fs::exists(take_dir / "markers_unlabelled.c3d"));

  const auto json = nlohmann::json::parse(io::ReadFileBytes(take_dir / "take.json"));
  EXPECT_EQ(json["format"], "facecap-take");
  EXPECT_EQ(json["take_id"], "s001-happy-1");
  EXPECT_EQ(json["sentence_id"], "s001");
  EXPECT_EQ(json["text"], "Hej på dig");
  EXPECT_EQ(json["emotion"], "happy");
  EXPECT_EQ(json["frames"], 20);
  EXPECT_EQ(json["first_frame"], 1);
  EXPECT_EQ(json["tracker_first_frame"], 10);
  EXPECT_EQ(json["capture_start_s"], 0.100007);
  EXPECT_EQ(json["timecode"], "10:20:30:10");
  EXPECT_EQ(json["timecode_fps"], 30);
  EXPECT_EQ(json["audio_file"], "audio/session.wav");
  EXPECT_EQ(json["dropped_frames"], nlohmann::json::array({3, 4}));
  EXPECT_EQ(json["dropped_frame_count"], 2);
  EXPECT_EQ(json["status"], "recorded");
  EXPECT_EQ(json["recovered"], false);
  EXPECT_EQ(json["history"][0]["stage"], "record");
  ASSERT_EQ(json["gaps"].size(), 1u);  // M1 occluded in rows 10..12 (frames 20–22)
  EXPECT_EQ(json["gaps"][0]["marker"], "M1");
  EXPECT_EQ(json["gaps"][0]["first_frame"], 10);
  EXPECT_EQ(json["gaps"][0]["frames"], 3);

  Catalog catalog = Catalog::Open(session.path());
  const auto row = catalog.FindTake("s001-happy-1");
  ASSERT_TRUE(row);
  EXPECT_EQ(row->frames, 20);
  EXPECT_EQ(row->dropped_frames, 2);
  EXPECT_EQ(row->status, "recorded");
  EXPECT_EQ(row->prompt_text, "Hej på dig");
  EXPECT_DOUBLE_EQ(row->duration_s, 0.2);
  ASSERT_EQ(catalog.Events("s001-happy-1").size(), 1u);
  EXPECT_EQ(catalog.Events("s001-happy-1")[0].text, "marker swap?");
  EXPECT_EQ(catalog.Events("s001-happy-1")[0].kind, "other");
  EXPECT_NEAR(catalog.Events("s001-happy-1")[0].time_s, 0.051, 1e-12);
  EXPECT_NEAR(json["events"][0]["time_s"].get<double>(), 0.051, 1e-12);
}

TEST(RecorderTest, NeverOverwritesAnExistingTake) {
  test::TempDir session;
  auto rng = test::Rng(11);
  {
    TakeRecorder recorder;
    recorder.Begin(session.path(), Info("s001-happy-1"), Description(2));
    recorder.Add(RandomFrame(rng, 1, 2, 0));
    recorder.Finish();
  }
  const std::string before = io::ReadFileBytes(session / "takes/s001-happy-1/markers.c3d");
  TakeRecorder again;
  EXPECT_THROW(again.Begin(session.path(), Info("s001-happy-1"), Description(2)), IoError);
  EXPECT_FALSE(again.recording());
  EXPECT_EQ(io::ReadFileBytes(session / "takes/s001-happy-1/markers.c3d"), before);
}

TEST(RecorderTest, TakeIdsThatCouldEscapeTheSessionAreRejected) {
  // The session inside a folder of the test's own, so "what escaped" is all that folder can hold.
  test::TempDir outside;
  const fs::path session = outside / "session";
  fs::create_directories(session);
  TakeRecorder recorder;
  for (const std::string& id : std::vector<std::string>{"../x", "a/b", "..", ".", ".hidden", "", std::string("a\0b", 3), "a\\b", "x/../../y"}) {
    EXPECT_THROW(recorder.Begin(session, Info(id), Description(2)), OptionsError) << id;
  }
  EXPECT_EQ(std::distance(fs::directory_iterator(outside.path()), fs::directory_iterator()), 1) << "only the session";
  EXPECT_NO_THROW(core::CheckTakeId("s014-angry-1"));
  StreamDescription no_rate = Description(2);
  no_rate.rate_hz = 0;
  EXPECT_THROW(recorder.Begin(session, Info("ok"), no_rate), OptionsError);
}

TEST(RecorderTest, LatencyStatsCoverEveryStampedFrame) {
  test::TempDir session;
  auto rng = test::Rng(12);
  TakeRecorder recorder;
  recorder.Begin(session.path(), Info("t-1"), Description(2));
  const auto now_ns = [] {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  };
  const std::int64_t first_stamp_ns = now_ns() - 1'000'000;
  for (std::uint32_t n = 1; n <= 200; ++n) {
    Frame f = RandomFrame(rng, n, 2, 0);
    f.received_ns = now_ns() - 1'000'000;  // 1 ms ago
    recorder.Add(f);
  }
  const RecorderStats stats = recorder.stats();
  // No latency can exceed the time since the first frame was stamped (however busy the machine).
  const double since_first_ms = static_cast<double>(now_ns() - first_stamp_ns) / 1e6;
  EXPECT_EQ(stats.frames, 200u);
  EXPECT_GE(stats.p50_ms, 1.0);
  EXPECT_LE(stats.p50_ms, stats.p99_ms);
  EXPECT_LE(stats.p99_ms, stats.max_ms);
  EXPECT_LE(stats.max_ms, since_first_ms);
  recorder.Finish();
}

TEST(RecorderTest, AnUnfinishedTakeIsRecoveredOnceWithEveryFrame) {
  test::TempDir session;
  auto rng = test::Rng(13);
  std::vector<Frame> sent;
  {
    TakeRecorder recorder;
    recorder.Begin(session.path(), Info("s002-sad-1"), Description(2));
    for (std::uint32_t n = 1; n <= 30; ++n) {
      sent.push_back(RandomFrame(rng, n, 2, 0));
      recorder.Add(sent.back());
    }
  }  // destroyed without Finish: the journal is synced but not closed
  const fs::path take_dir = session / "takes/s002-sad-1";
  EXPECT_FALSE(fs::exists(take_dir / "markers.c3d"));
  const RecoverySummary summary = RecoverSession(session.path());
  ASSERT_EQ(summary.takes.size(), 1u);
  EXPECT_TRUE(summary.failures.empty());
  EXPECT_EQ(summary.takes[0].frames_received, 30);
  EXPECT_FALSE(summary.takes[0].journal_closed);
  EXPECT_TRUE(summary.takes[0].recovered);
  const core::Take take = io::ReadC3d(take_dir / "markers.c3d");
  ASSERT_EQ(take.frame_count(), 30);
  for (std::int64_t r = 0; r < 30; ++r)
    for (int k = 0; k < 6; ++k) {
      const float expected = sent[static_cast<std::size_t>(r)].positions[static_cast<std::size_t>(k)];
      if (std::isnan(expected)) EXPECT_FALSE(take.IsPresent(r, k / 3));
      else EXPECT_EQ(take.positions(r, k), expected) << "row " << r;
    }
  const auto json = nlohmann::json::parse(io::ReadFileBytes(take_dir / "take.json"));
  EXPECT_EQ(json["recovered"], true);
  EXPECT_EQ(json["history"].back()["stage"], "recover");
  EXPECT_TRUE(Catalog::Open(session.path()).FindTake("s002-sad-1")->recovered);

  // Finalised from exactly this journal (take.json records its size): a second pass leaves it.
  const RecoverySummary again = RecoverSession(session.path());
  EXPECT_TRUE(again.takes.empty());
  EXPECT_EQ(again.already_final, 1);
}

TEST(RecorderTest, FinishedTakesAreLeftAloneByRecovery) {
  test::TempDir session;
  auto rng = test::Rng(14);
  TakeRecorder recorder;
  recorder.Begin(session.path(), Info("s003-calm-1"), Description(2));
  recorder.Add(RandomFrame(rng, 5, 2, 0));
  recorder.Finish();
  const RecoverySummary summary = RecoverSession(session.path());
  EXPECT_TRUE(summary.takes.empty());
  EXPECT_EQ(summary.already_final, 1);
}

TEST(RecorderTest, AnUnlabelledStreamBecomesTracks) {
  test::TempDir session;
  StreamDescription d;
  d.rate_hz = 50.0;
  d.unlabelled = true;
  TakeRecorder recorder;
  recorder.Begin(session.path(), Info("u-1"), d);
  for (std::uint32_t n = 1; n <= 4; ++n) {
    Frame f;
    f.frame_number = n;
    f.unlabelled.push_back({1.0f * n, 2.0f, 3.0f, 0.5f, 7});
    if (n % 2 == 0) f.unlabelled.push_back({-1.0f * n, 0.0f, 0.0f, 0.5f, 9});
    recorder.Add(f);
  }
  const TakeSummary summary = recorder.Finish();
  EXPECT_TRUE(summary.warnings.empty()) << summary.warnings.front();
  const core::Take tracks = io::ReadC3d(session / "takes/u-1/markers_unlabelled.c3d");
  ASSERT_EQ(tracks.marker_names, (std::vector<std::string>{"U7", "U9"}));
  ASSERT_EQ(tracks.frame_count(), 4);
  EXPECT_EQ(tracks.positions(3, 0), 4.0f);
  EXPECT_EQ(tracks.positions(3, 3), -4.0f);
  EXPECT_FALSE(tracks.IsPresent(0, 1));
  const auto json = nlohmann::json::parse(io::ReadFileBytes(session / "takes/u-1/take.json"));
  EXPECT_EQ(json["markers_unlabelled"], "markers_unlabelled.c3d");
}

TEST(RecorderTest, AnEmptyTakeFinalises) {
  test::TempDir session;
  TakeRecorder recorder;
  recorder.Begin(session.path(), Info("empty-1"), Description(2));
  const TakeSummary summary = recorder.Finish();
  EXPECT_EQ(summary.rows, 0);
  EXPECT_TRUE(fs::exists(session / "takes/empty-1/take.json"));
}

}  // namespace
}  // namespace facecap::acq
