// A damaged recording journal loses only the damaged bytes: one flipped byte in the middle costs
// that record alone (every intact record before and after it is recovered, the skipped range is
// reported), and a flipped bit in the header never loses the take.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <random>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "acquisition/recorder/journal.h"
#include "acquisition/recorder/recorder.h"
#include "core/error.h"
#include "core/io/byte_codec.h"
#include "core/io/c3d.h"
#include "core/io/file_util.h"
#include "core/take_info.h"
#include "tests/test_support.h"

namespace facecap::acq {
namespace {

namespace fs = std::filesystem;
constexpr int kMarkers = 4;
constexpr double kRate = 100.0;

StreamDescription Description() {
  StreamDescription d;
  d.rate_hz = kRate;
  for (int m = 0; m < kMarkers; ++m) d.marker_names.push_back("Marker" + std::to_string(m + 1));
  return d;
}

TakeInfo Info() {
  TakeInfo info;
  info.take_id = "s001-happy-1";
  info.sentence_id = "s001";
  info.emotion = "happy";
  info.take_number = 1;
  return info;
}

Frame FrameFor(std::mt19937_64& rng, std::uint32_t n) {
  std::uniform_real_distribution<float> coord(-300.0f, 300.0f);
  Frame f;
  f.frame_number = n;
  f.timestamp_us = static_cast<std::int64_t>(n) * 10'000;  // 100 Hz
  f.received_ns = 1'000'000'000 + static_cast<std::int64_t>(n) * 10'000'000;
  for (int k = 0; k < 3 * kMarkers; ++k) f.positions.push_back(coord(rng));
  f.residuals.assign(kMarkers, 0.25f);
  return f;
}

// Where each record of a journal starts, by its own framing (independent of the reader).
std::vector<std::size_t> RecordStarts(const std::string& bytes) {
  std::vector<std::size_t> starts;
  std::size_t pos = 16 + io::GetU32(bytes.data() + 12) + 4;
  while (pos + 12 <= bytes.size()) {
    starts.push_back(pos);
    pos += 12 + io::GetU32(bytes.data() + pos + 4);
  }
  return starts;
}

std::uint32_t TypeAt(const std::string& bytes, std::size_t pos) { return io::GetU32(bytes.data() + pos); }
constexpr std::uint32_t kFram = 0x4D415246, kHead = 0x44414548;

struct Recorded {
  std::vector<Frame> frames;
  std::string bytes;
  fs::path journal;
};

// Records `count` frames into a session's take and leaves it unfinished (as a crash would).
Recorded RecordInterrupted(const fs::path& session, int count, std::uint64_t salt) {
  auto rng = test::Rng(salt);
  Recorded out;
  {
    RecorderOptions options;
    options.update_catalog = false;
    TakeRecorder recorder(options);
    recorder.Begin(session, Info(), Description());
    for (int i = 0; i < count; ++i) {
      out.frames.push_back(FrameFor(rng, static_cast<std::uint32_t>(100 + i)));
      recorder.Add(out.frames.back());
    }
    recorder.AddEvent({SourceEvent::Kind::kOther, "marker", 1'000'000'000 + 5 * 10'000'000});
  }  // destroyed without Finish: synced, no CLOS record
  out.journal = session / "takes" / Info().take_id / kJournalFileName;
  out.bytes = io::ReadFileBytes(out.journal);
  return out;
}

void ExpectFramesAreTheOriginalsBut(const std::vector<Frame>& read, const std::vector<Frame>& original,
                                    std::optional<std::size_t> lost) {
  ASSERT_EQ(read.size(), original.size() - (lost ? 1 : 0));
  std::size_t r = 0;
  for (std::size_t i = 0; i < original.size(); ++i) {
    if (lost && i == *lost) continue;
    ASSERT_EQ(read[r].frame_number, original[i].frame_number) << "frame " << i;
    ASSERT_EQ(std::memcmp(read[r].positions.data(), original[i].positions.data(), 4 * original[i].positions.size()), 0)
        << "frame " << i;
    ++r;
  }
}

std::string Flip(std::string bytes, std::size_t at, int bit) {
  bytes[at] = static_cast<char>(bytes[at] ^ (1 << bit));
  return bytes;
}

TEST(JournalDamage, AFlippedByteMidJournalCostsOnlyItsRecord) {
  test::TempDir session;
  const Recorded recorded = RecordInterrupted(session.path(), 40, 1);
  const std::vector<std::size_t> starts = RecordStarts(recorded.bytes);
  std::vector<std::size_t> frame_starts;
  for (const std::size_t s : starts)
    if (TypeAt(recorded.bytes, s) == kFram) frame_starts.push_back(s);
  ASSERT_EQ(frame_starts.size(), 40u);
  const std::size_t lost = 20;
  const std::size_t begin = frame_starts[lost], end = frame_starts[lost + 1];
  auto rng = test::Rng(2);
  // The byte hit may be in the type, the length, the payload or the checksum: each costs one record.
  for (const std::size_t at : {begin, begin + 1 + rng() % 3, begin + 4 + rng() % 4, begin + 8 + rng() % (end - begin - 12),
                               end - 1 - rng() % 4}) {
    const std::string damaged = Flip(recorded.bytes, at, static_cast<int>(rng() % 8));
    const JournalContents read = ParseJournal(damaged, "damaged.fcj");
    ExpectFramesAreTheOriginalsBut(read.frames, recorded.frames, lost);
    ASSERT_EQ(read.skipped.size(), 1u) << "byte " << at << ": " << read.stop_reason;
    EXPECT_EQ(read.skipped[0].begin, begin);
    EXPECT_EQ(read.skipped[0].end, end);
    EXPECT_EQ(read.skipped[0].records, 1u);
    EXPECT_EQ(read.skipped_bytes(), end - begin);
    EXPECT_EQ(read.events.size(), 1u) << "the event after the damage is kept";
    EXPECT_NE(read.stop_reason.find(fmt::format("skipped 1 damaged stretch(es), {} bytes, at least 1 record(s)", end - begin)),
              std::string::npos)
        << read.stop_reason;
    EXPECT_NE(read.stop_reason.find(fmt::format("bytes {}..{}", begin, end)), std::string::npos) << read.stop_reason;
    EXPECT_TRUE(read.header_repair.empty());
    EXPECT_EQ(read.description.marker_names, Description().marker_names);
  }
}

TEST(JournalDamage, RecoverKeepsEveryIntactRecordAndReportsTheSkippedRange) {
  test::TempDir session;
  const Recorded recorded = RecordInterrupted(session.path(), 40, 3);
  std::vector<std::size_t> frame_starts;
  for (const std::size_t s : RecordStarts(recorded.bytes))
    if (TypeAt(recorded.bytes, s) == kFram) frame_starts.push_back(s);
  const std::size_t begin = frame_starts[17], end = frame_starts[18];
  io::WriteFileAtomically(recorded.journal, Flip(recorded.bytes, begin + 30, 3));

  const RecoverySummary summary = RecoverSession(session.path());
  ASSERT_EQ(summary.takes.size(), 1u) << (summary.failures.empty() ? "" : summary.failures.front());
  const TakeSummary& take = summary.takes[0];
  EXPECT_EQ(take.frames_received, 39);
  EXPECT_EQ(take.rows, 40) << "the lost frame's row is kept, as missing";
  EXPECT_EQ(take.dropped_frames, 1);
  // What `facecap recover` prints after the take: the skipped bytes, records and range.
  EXPECT_NE(take.journal_stop_reason.find(fmt::format("{} bytes, at least 1 record(s)", end - begin)), std::string::npos)
      << take.journal_stop_reason;
  EXPECT_NE(take.journal_stop_reason.find(fmt::format("bytes {}..{}", begin, end)), std::string::npos);

  const core::Take markers = io::ReadC3d(take.take_dir / "markers.c3d");
  for (std::int64_t r = 0; r < 40; ++r) {
    const bool present = markers.IsPresent(r, 0);
    EXPECT_EQ(present, r != 17) << "row " << r;
    if (present) {
      EXPECT_EQ(markers.positions(r, 0), recorded.frames[static_cast<std::size_t>(r)].positions[0]) << "row " << r;
    }
  }
  // The take's history says what was skipped.
  const core::TakeInfo info = core::TakeInfo::Load(take.take_dir / "take.json");
  EXPECT_EQ(info.emotion, "happy");
  const auto recover = std::find_if(info.history.begin(), info.history.end(),
                                    [](const core::HistoryEntry& e) { return e.stage == core::Stage::kRecover; });
  ASSERT_NE(recover, info.history.end());
  EXPECT_EQ(recover->details.value("skipped_bytes", 0u), end - begin);
  EXPECT_EQ(recover->details.value("skipped_records", 0u), 1u);
  ASSERT_TRUE(recover->details.contains("skipped_ranges"));
  EXPECT_EQ(recover->details["skipped_ranges"][0].value("begin", 0u), begin);
  EXPECT_EQ(recover->details["skipped_ranges"][0].value("end", 0u), end);
  ASSERT_TRUE(info.recording);
  EXPECT_EQ(info.recording->journal_stop_reason, take.journal_stop_reason);

#ifdef FACECAP_CLI
  // `facecap recover` on the same damage prints the skipped range (a fresh copy: the take above is final).
  test::TempDir again;
  const Recorded second = RecordInterrupted(again.path(), 40, 3);
  std::vector<std::size_t> second_starts;
  for (const std::size_t s : RecordStarts(second.bytes))
    if (TypeAt(second.bytes, s) == kFram) second_starts.push_back(s);
  const std::size_t second_bytes = second_starts[18] - second_starts[17];
  io::WriteFileAtomically(second.journal, Flip(second.bytes, second_starts[17] + 30, 3));
  FILE* pipe = ::popen((std::string("'") + FACECAP_CLI + "' recover '" + again.path().string() + "' 2>&1").c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) output.append(buffer, n);
  EXPECT_EQ(::pclose(pipe), 0) << output;
  std::printf("facecap recover said:\n%s", output.c_str());
  EXPECT_NE(output.find("recovered s001-happy-1: 39 frames"), std::string::npos) << output;
  EXPECT_NE(output.find(fmt::format("skipped 1 damaged stretch(es), {} bytes, at least 1 record(s)", second_bytes)),
            std::string::npos)
      << output;
#endif
}

TEST(JournalDamage, AFlippedHeaderBitNeverLosesTheTake) {
  test::TempDir session;
  const Recorded recorded = RecordInterrupted(session.path(), 12, 4);
  const std::size_t json_length = io::GetU32(recorded.bytes.data() + 12);
  const std::size_t header_bytes = 16 + json_length + 4;
  const JournalContents whole = ParseJournal(recorded.bytes, "whole.fcj");
  auto rng = test::Rng(5);
  // Every header byte, one random bit each: magic, version, length, JSON text, checksum.
  for (std::size_t at = 0; at < header_bytes; ++at) {
    const JournalContents read = ParseJournal(Flip(recorded.bytes, at, static_cast<int>(rng() % 8)), "header.fcj");
    ExpectFramesAreTheOriginalsBut(read.frames, recorded.frames, std::nullopt);
    ASSERT_NE(read.header_repair.find("rebuilt from its copy"), std::string::npos) << "byte " << at << ": " << read.header_repair;
    EXPECT_EQ(read.description.marker_names, whole.description.marker_names) << "byte " << at;
    EXPECT_EQ(read.description.rate_hz, kRate) << "byte " << at;
    EXPECT_EQ(read.metadata, whole.metadata) << "byte " << at;
    EXPECT_EQ(read.created_utc, whole.created_utc);
    EXPECT_TRUE(read.skipped.empty()) << read.stop_reason;
  }
  // And through recovery: the take comes back whole, its facts from the copy.
  io::WriteFileAtomically(recorded.journal, Flip(recorded.bytes, 40, 2));
  const RecoverySummary summary = RecoverSession(session.path());
  ASSERT_EQ(summary.takes.size(), 1u) << (summary.failures.empty() ? "" : summary.failures.front());
  EXPECT_EQ(summary.takes[0].frames_received, 12);
  EXPECT_NE(summary.takes[0].journal_stop_reason.find("header damaged"), std::string::npos);
  const core::TakeInfo info = core::TakeInfo::Load(summary.takes[0].take_dir / "take.json");
  EXPECT_EQ(info.emotion, "happy");
  EXPECT_EQ(info.sentence_id, "s001");
  EXPECT_EQ(info.rate_hz, kRate);
  EXPECT_EQ(io::ReadC3d(summary.takes[0].take_dir / "markers.c3d").marker_names, Description().marker_names);
  const auto recover = std::find_if(info.history.begin(), info.history.end(),
                                    [](const core::HistoryEntry& e) { return e.stage == core::Stage::kRecover; });
  ASSERT_NE(recover, info.history.end());
  EXPECT_NE(recover->details.value("header_repair", "").find("copy"), std::string::npos);
}

// A journal as writers before the header copy made it: the same bytes without the HEAD record.
std::string WithoutHeaderCopy(const std::string& bytes) {
  const std::size_t first = RecordStarts(bytes).front();
  EXPECT_EQ(TypeAt(bytes, first), kHead);
  return bytes.substr(0, first) + bytes.substr(first + 12 + io::GetU32(bytes.data() + first + 4));
}

TEST(JournalDamage, AnOlderJournalsDamagedHeaderIsRebuiltFromItsTextOrItsFrames) {
  test::TempDir session;
  const Recorded recorded = RecordInterrupted(session.path(), 12, 6);
  const std::string legacy = WithoutHeaderCopy(recorded.bytes);
  const JournalContents whole = ParseJournal(legacy, "legacy.fcj");
  ASSERT_EQ(whole.frames.size(), 12u);
  ASSERT_TRUE(whole.header_repair.empty());
  const std::size_t json_length = io::GetU32(legacy.data() + 12);
  const std::string json = legacy.substr(16, json_length);
  {  // a flipped bit in a string keeps the text readable: used as read, its rate confirmed by the frames
    const std::size_t at = 16 + json.find("Marker3") + 2;
    const JournalContents read = ParseJournal(Flip(legacy, at, 0), "legacy.fcj");
    ExpectFramesAreTheOriginalsBut(read.frames, recorded.frames, std::nullopt);
    EXPECT_NE(read.header_repair.find("its text was used as read"), std::string::npos) << read.header_repair;
    EXPECT_EQ(read.description.rate_hz, kRate);
    EXPECT_EQ(read.metadata.value("emotion", ""), "happy");
  }
  {  // the rate's digits hit: the frames' own rate wins
    const std::size_t at = 16 + json.find("\"rate_hz\":100") + 10;
    const JournalContents read = ParseJournal(Flip(legacy, at, 3), "legacy.fcj");  // '1' → '9'
    EXPECT_EQ(read.description.rate_hz, kRate) << read.header_repair;
    EXPECT_NE(read.header_repair.find("replaced by the frames' 100 Hz"), std::string::npos) << read.header_repair;
  }
  {  // the length field hit: the text still ends where the first intact record begins
    const JournalContents read = ParseJournal(Flip(legacy, 13, 6), "legacy.fcj");
    ExpectFramesAreTheOriginalsBut(read.frames, recorded.frames, std::nullopt);
    EXPECT_EQ(read.description.marker_names, whole.description.marker_names) << read.header_repair;
    EXPECT_EQ(read.metadata, whole.metadata);
  }
  {  // the text no longer parses: the stream comes from the frames (rate, marker count)
    const JournalContents read = ParseJournal(Flip(legacy, 16, 1), "legacy.fcj");  // '{' → 'y'
    ExpectFramesAreTheOriginalsBut(read.frames, recorded.frames, std::nullopt);
    EXPECT_EQ(read.description.rate_hz, kRate);
    EXPECT_EQ(read.description.marker_names, (std::vector<std::string>{"M001", "M002", "M003", "M004"}));
    EXPECT_NE(read.header_repair.find("rebuilt from the frames"), std::string::npos) << read.header_repair;
    // Recovery still finalises the take (its id from the folder).
    io::WriteFileAtomically(recorded.journal, Flip(legacy, 16, 1));
    const RecoverySummary summary = RecoverSession(session.path());
    ASSERT_EQ(summary.takes.size(), 1u) << (summary.failures.empty() ? "" : summary.failures.front());
    EXPECT_EQ(summary.takes[0].frames_received, 12);
    EXPECT_EQ(core::TakeInfo::Load(summary.takes[0].take_dir / "take.json").take_id, Info().take_id);
  }
}

TEST(JournalDamage, EverySingleBitFlipCostsAtMostOneRecord) {
  test::TempDir dir;
  const fs::path path = dir / kJournalFileName;
  auto rng = test::Rng(7);
  std::vector<Frame> frames;
  {
    JournalWriter writer(path, Description(), {{"take_id", "t"}});
    for (std::uint32_t n = 1; n <= 6; ++n) {
      frames.push_back(FrameFor(rng, n));
      writer.Append(frames.back());
    }
    writer.Close();
  }
  const std::string bytes = io::ReadFileBytes(path);
  for (std::size_t at = 0; at < bytes.size(); ++at) {
    const JournalContents read = ParseJournal(Flip(bytes, at, static_cast<int>(rng() % 8)), "flip.fcj");
    ASSERT_GE(read.frames.size(), 5u) << "byte " << at << ": " << read.stop_reason;
    EXPECT_LE(read.skipped.size(), 1u) << "byte " << at;
    EXPECT_EQ(read.description.marker_names, Description().marker_names) << "byte " << at;
    std::size_t i = 0;
    for (const Frame& f : read.frames) {
      while (i < frames.size() && frames[i].frame_number != f.frame_number) ++i;
      ASSERT_LT(i, frames.size()) << "byte " << at << ": a frame that was never written";
      ASSERT_EQ(f.positions, frames[i].positions) << "byte " << at;
    }
  }
}

TEST(JournalDamage, GarbageBetweenRecordsIsSkippedAndAFileOfNearRecordsStaysCheap) {
  test::TempDir dir;
  const fs::path path = dir / kJournalFileName;
  auto rng = test::Rng(8);
  std::vector<Frame> frames;
  {
    JournalWriter writer(path, Description(), {{"take_id", "t"}});
    for (std::uint32_t n = 1; n <= 10; ++n) {
      frames.push_back(FrameFor(rng, n));
      writer.Append(frames.back());
    }
    writer.Close();
  }
  const std::string bytes = io::ReadFileBytes(path);
  const std::vector<std::size_t> starts = RecordStarts(bytes);
  // 3000 bytes of "FRAM" + lengths that fit but never verify, spliced in before the 6th frame.
  std::string junk;
  while (junk.size() < 3000) {
    io::PutU32(junk, kFram);
    io::PutU32(junk, static_cast<std::uint32_t>(rng() % 2000));
  }
  const std::size_t at = starts[6];  // [0] is the header copy
  const std::string spliced = bytes.substr(0, at) + junk + bytes.substr(at);
  const JournalContents read = ParseJournal(spliced, "junk.fcj");
  ExpectFramesAreTheOriginalsBut(read.frames, frames, std::nullopt);
  ASSERT_EQ(read.skipped.size(), 1u) << read.stop_reason;
  EXPECT_EQ(read.skipped[0].begin, at);
  EXPECT_EQ(read.skipped[0].end, at + junk.size());
  EXPECT_TRUE(read.closed);
}

TEST(JournalDamage, NotAJournalIsStillRefused) {
  std::string noise(4096, '\0');
  auto rng = test::Rng(9);
  for (char& c : noise) c = static_cast<char>(rng());
  EXPECT_THROW(ParseJournal(noise, "noise.fcj"), FormatError);
  EXPECT_THROW(ParseJournal("FCJRNL\r\n", "short.fcj"), FormatError);
  try {
    ParseJournal(noise, "noise.fcj");
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("noise.fcj"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace facecap::acq
