// facecap audio import (prep/audio_import.h) against the simulator's truth. The acceptance test is
// the paper's DAT case end to end: a simulated session, a markers-only copy of it (no audio_file,
// no audio/), the session's one long recording imported from outside the copy, then prep of
// both; the two corpora must hold the same takes, FAPs and phones. Around it: per-take files in
// shuffled order (with and without the take names), a file without sync, a take cut out of the
// recording, an aborted capture, the same file twice, a different file already under the name,
// a dry run, takes that already have audio (--replace), LTC, and the matching rule on its own.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/take_info.h"
#include "prep/audio_import.h"
#include "prep/corpus_reader.h"
#include "prep/pipeline.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using prep::ImportedTake;

fs::path Simulate(const fs::path& out, int sentences, sim::AudioMode audio, sim::SyncMode sync, std::uint64_t salt) {
  auto options = SmallSession(out, sentences, {Emotion::kNeutral, Emotion::kAngry}, Seed() + salt);
  options.max_drift_ppm = 20;
  options.audio = audio;
  options.sync = sync;
  sim::Simulate(options);
  return out;
}

// What a lab has after recording markers without audio: takes/, session.json, layout.json,
// prompts.tsv and labels/, every take.json without audio_file; no audio/, no truth/.
fs::path MarkersOnlyCopy(const fs::path& session, const fs::path& copy) {
  fs::create_directories(copy);
  for (const char* name : {"takes", "labels"}) fs::copy(session / name, copy / name, fs::copy_options::recursive);
  for (const char* name : {"session.json", "layout.json", "prompts.tsv"}) fs::copy_file(session / name, copy / name);
  for (const auto& entry : fs::directory_iterator(copy / "takes")) {
    core::TakeInfo info = core::TakeInfo::Load(entry.path() / "take.json");
    info.audio_file.reset();
    info.Save(entry.path() / "take.json");
  }
  return copy;
}

std::vector<std::string> TakeIds(const fs::path& session) {
  std::vector<std::string> ids;
  for (const auto& entry : fs::directory_iterator(session / "takes")) ids.push_back(entry.path().filename().string());
  std::sort(ids.begin(), ids.end());
  return ids;
}

std::map<std::string, std::string> TakeJsonBytes(const fs::path& session) {
  std::map<std::string, std::string> bytes;
  for (const auto& id : TakeIds(session)) bytes[id] = ReadText(core::TakeInfoPath(session, id));
  return bytes;
}

const ImportedTake& Find(const prep::AudioImportReport& report, const std::string& id) {
  for (const auto& take : report.takes)
    if (take.take_id == id) return take;
  throw std::runtime_error("no take " + id + " in the report");
}

double TruthOffset(const fs::path& session, const std::string& id) {
  return ReadJson(session / "truth" / id / "sync.json")["offset_s"].get<double>();
}

// Every take imported, pointing at `file` (or at truth's file when empty), frame 0 where truth has it.
void ExpectAllImported(const prep::AudioImportReport& report, const fs::path& original, const fs::path& copy,
                       const std::string& file, double max_error_s) {
  ASSERT_EQ(report.takes.size(), TakeIds(copy).size());
  for (const auto& take : report.takes) {
    EXPECT_EQ(take.result, ImportedTake::kImported) << take.take_id << ": " << take.reason;
    const auto truth = ReadJson(original / "truth" / take.take_id / "sync.json");
    EXPECT_EQ(take.audio_file, file.empty() ? truth["audio_file"].get<std::string>() : file) << take.take_id;
    EXPECT_NEAR(take.frame0_audio_s, truth["offset_s"].get<double>(), max_error_s) << take.take_id;
    const core::TakeInfo info = core::TakeInfo::Load(core::TakeInfoPath(copy, take.take_id));
    EXPECT_EQ(info.audio_file.value_or(""), take.audio_file) << take.take_id;
    const core::HistoryEntry* entry = info.LastEntry(core::Stage::kAudioImport);
    ASSERT_NE(entry, nullptr) << take.take_id;
    EXPECT_EQ(entry->details["file"], take.audio_file);
    EXPECT_EQ(entry->details["capture"], take.capture);
    EXPECT_EQ(entry->details["frame0_audio_s"].get<double>(), take.frame0_audio_s);
    EXPECT_EQ(entry->details["mode"], take.mode);
  }
}

// Prep with sync as the only stage: each take's fitted offset against truth.
void ExpectPrepSyncs(const fs::path& copy, const fs::path& original, double max_error_s) {
  prep::PrepOptions options;
  options.stages = {prep::Stage::kSync};
  const prep::PrepReport report = prep::RunPrep(copy, options);
  for (const auto& take : report.takes) {
    ASSERT_TRUE(take.ok) << take.id << ": " << take.failed_stage << ": " << take.error;
    EXPECT_NEAR(take.stages["sync"]["offset_s"].get<double>(), TruthOffset(original, take.id), max_error_s) << take.id;
  }
}

// One pulse-synced session recording shared by the tests that only read it.
class DatSession : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    Simulate(*dir_ / "s", 3, sim::AudioMode::kSession, sim::SyncMode::kPulses, 0);
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path Original() { return *dir_ / "s"; }
  static fs::path Recording() { return *dir_ / "s" / "audio" / "session.wav"; }
  static TempDir* dir_;
  TempDir dir;
};
TempDir* DatSession::dir_ = nullptr;

// The acceptance test: markers-only copy + the recording imported + prep = the session's corpus.
TEST_F(DatSession, ImportThenPrepGivesTheSameCorpusAsTheOriginal) {
  const fs::path copy = MarkersOnlyCopy(Original(), dir / "markers-only");
  const std::string recording_before = ReadText(Recording());
  const prep::AudioImportReport report = prep::ImportAudio(copy, {Recording()}, {});
  EXPECT_TRUE(report.ok());
  ExpectAllImported(report, Original(), copy, "audio/session.wav", 1e-4);
  ASSERT_EQ(report.files.size(), 1u);
  EXPECT_TRUE(report.files[0].placement == "hard link" || report.files[0].placement == "copy") << report.files[0].placement;
  EXPECT_EQ(report.files[0].mode, prep::SyncOptions::kPulses);
  EXPECT_EQ(report.files[0].captures.size(), 6u);
  EXPECT_TRUE(report.files[0].unmatched_captures.empty());
  EXPECT_TRUE(report.notes.empty());
  EXPECT_EQ(ReadText(copy / "audio" / "session.wav"), recording_before);
  EXPECT_EQ(ReadText(Recording()), recording_before);  // the input is never written

  // The reference is prepared in a copy, so the shared session stays as simulated.
  const fs::path original = dir / "original";
  fs::copy(Original(), original, fs::copy_options::recursive);
  prep::PrepOptions options;
  options.export_split.test_sentences_per_emotion = 1;
  for (const fs::path& session : {copy, original}) {
    const prep::PrepReport prepared = prep::RunPrep(session, options);
    ASSERT_EQ(prepared.takes.size(), 6u);
    for (const auto& take : prepared.takes) ASSERT_TRUE(take.ok) << session << " " << take.id << ": " << take.error;
  }
  const prep::Corpus imported = prep::ReadCorpus(copy / "corpus.h5");
  const prep::Corpus reference = prep::ReadCorpus(original / "corpus.h5");
  ASSERT_EQ(imported.utterances.size(), 6u);
  ASSERT_EQ(imported.utterances.size(), reference.utterances.size());
  EXPECT_EQ(imported.fap_ids, reference.fap_ids);
  double fap_difference = 0, phone_difference = 0, largest_fap = 0;
  std::size_t phones = 0, fap_values = 0;
  for (std::size_t u = 0; u < reference.utterances.size(); ++u) {
    const prep::CorpusUtterance &a = imported.utterances[u], &b = reference.utterances[u];
    ASSERT_EQ(a.id, b.id);
    EXPECT_EQ(a.split, b.split) << a.id;
    EXPECT_EQ(a.emotion, b.emotion) << a.id;
    ASSERT_EQ(a.faps.rows(), b.faps.rows()) << a.id;
    ASSERT_EQ(a.faps.cols(), b.faps.cols()) << a.id;
    for (Eigen::Index i = 0; i < a.faps.size(); ++i) {
      const double x = a.faps.data()[i], y = b.faps.data()[i];
      ASSERT_EQ(std::isnan(x), std::isnan(y)) << a.id << " FAP value " << i;
      if (std::isnan(x)) continue;
      fap_difference = std::max(fap_difference, std::abs(x - y));
      largest_fap = std::max(largest_fap, std::abs(y));
      ++fap_values;
    }
    ASSERT_EQ(a.phones.size(), b.phones.size()) << a.id;
    for (std::size_t p = 0; p < a.phones.size(); ++p) {
      EXPECT_EQ(a.phones[p].label, b.phones[p].label) << a.id << " phone " << p;
      phone_difference = std::max({phone_difference, std::abs(a.phones[p].start_s - b.phones[p].start_s),
                                   std::abs(a.phones[p].end_s - b.phones[p].end_s)});
    }
    phones += a.phones.size();
    ASSERT_EQ(a.visemes.size(), b.visemes.size()) << a.id;
  }
  EXPECT_GT(fap_values, 1000u);
  EXPECT_GT(largest_fap, 10.0);  // real motion was compared, not empty or zero FAPs
  EXPECT_GT(phones, 50u);
  EXPECT_LE(fap_difference, 1e-3);     // FAPU
  EXPECT_LE(phone_difference, 1e-3);   // s
  RecordProperty("max_fap_difference_fapu", std::to_string(fap_difference));
  RecordProperty("max_phone_difference_s", std::to_string(phone_difference));
  std::printf("corpora compared: %zu FAP values, max difference %g FAPU; %zu phones, max boundary difference %g s\n",
              fap_values, fap_difference, phones, phone_difference);
}

TEST_F(DatSession, DryRunWritesNothing) {
  const fs::path copy = MarkersOnlyCopy(Original(), dir / "c");
  const auto before = TakeJsonBytes(copy);
  prep::AudioImportOptions options;
  options.dry_run = true;
  const prep::AudioImportReport report = prep::ImportAudio(copy, {Recording()}, options);
  EXPECT_TRUE(report.dry_run);
  EXPECT_EQ(report.Count(ImportedTake::kImported), 6);  // what it would do
  EXPECT_FALSE(report.files[0].placement.empty());
  EXPECT_EQ(TakeJsonBytes(copy), before);
  EXPECT_FALSE(fs::exists(copy / "audio"));
}

TEST_F(DatSession, FileWithoutSyncIsNamedAndTheOthersAreStillImported) {
  const fs::path copy = MarkersOnlyCopy(Original(), dir / "c");
  core::AudioTrack speech_only = io::ReadAudio(Recording());
  speech_only.samples.col(1).setZero();
  io::WriteAudio(speech_only, dir / "speech-only.wav");
  const prep::AudioImportReport report = prep::ImportAudio(copy, {dir / "speech-only.wav", Recording()}, {});
  ASSERT_EQ(report.files.size(), 2u);
  EXPECT_NE(report.files[0].error.find("speech-only.wav"), std::string::npos) << report.files[0].error;
  EXPECT_NE(report.files[0].error.find("no pulse train, start/stop pulses or LTC found in channel 2"), std::string::npos)
      << report.files[0].error;
  EXPECT_TRUE(report.files[1].error.empty()) << report.files[1].error;
  EXPECT_FALSE(report.ok());
  ExpectAllImported(report, Original(), copy, "audio/session.wav", 1e-4);
}

// A take whose capture is missing from the recording (its sync cut out) is found nowhere: named
// with what was looked for where, and left unchanged; the others are imported.
TEST_F(DatSession, TakeCutOutOfTheRecordingIsReportedAndLeftUnchanged) {
  const fs::path copy = MarkersOnlyCopy(Original(), dir / "c");
  const std::string cut_id = "s002-neutral-1";
  const core::TakeInfo cut_info = core::TakeInfo::Load(core::TakeInfoPath(copy, cut_id));
  core::AudioTrack audio = io::ReadAudio(Recording());
  const auto from = static_cast<Eigen::Index>((TruthOffset(Original(), cut_id) - 0.1) * audio.rate_hz);
  const auto count = static_cast<Eigen::Index>((cut_info.duration_s() + 0.2) * audio.rate_hz);
  audio.samples.block(from, 1, count, 1).setZero();
  io::WriteAudio(audio, dir / "cut.wav", io::AudioEncoding::kFloat32);
  const std::string before = ReadText(core::TakeInfoPath(copy, cut_id));

  const prep::AudioImportReport report = prep::ImportAudio(copy, {dir / "cut.wav"}, {});
  const ImportedTake& cut = Find(report, cut_id);
  EXPECT_EQ(cut.result, ImportedTake::kNotFound);
  char start[32];
  std::snprintf(start, sizeof start, "%.2f", *cut_info.capture_start_s);
  const std::string expected = "no capture of " + std::to_string(cut_info.frames) + " frames near " + start;
  EXPECT_NE(cut.reason.find(expected), std::string::npos) << cut.reason;
  EXPECT_NE(cut.reason.find(" s of tracker time in cut.wav (expected at audio "), std::string::npos) << cut.reason;
  EXPECT_EQ(ReadText(core::TakeInfoPath(copy, cut_id)), before);
  EXPECT_EQ(report.Count(ImportedTake::kImported), 5);
  EXPECT_TRUE(report.ok());  // a take in no file is not a file error
  ASSERT_EQ(report.notes.size(), 1u);
  EXPECT_NE(report.notes[0].find("1 take(s) still have no audio_file (" + cut_id), std::string::npos) << report.notes[0];
}

// A capture that was aborted and never saved as a take is an extra capture in the recording.
TEST_F(DatSession, AbortedCaptureIsLeftOverAndTheRestImported) {
  const fs::path copy = MarkersOnlyCopy(Original(), dir / "c");
  // The take captured first: its capture then lies before every other.
  std::string first;
  double first_start = INFINITY;
  for (const auto& id : TakeIds(copy)) {
    const core::TakeInfo info = core::TakeInfo::Load(core::TakeInfoPath(copy, id));
    if (*info.capture_start_s < first_start) first_start = *info.capture_start_s, first = id;
  }
  fs::remove_all(copy / "takes" / first);
  const prep::AudioImportReport report = prep::ImportAudio(copy, {Recording()}, {});
  ExpectAllImported(report, Original(), copy, "audio/session.wav", 1e-4);
  ASSERT_EQ(report.files[0].unmatched_captures.size(), 1u);
  EXPECT_EQ(report.files[0].unmatched_captures[0].rfind("capture 1: ", 0), 0u) << report.files[0].unmatched_captures[0];
  EXPECT_TRUE(report.files[0].warnings.empty());  // its length differs from the next take's
  ExpectPrepSyncs(copy, Original(), 5e-5);
}

// Ten neutral sentences: s001, s009 and s010 last 229 frames, s006 and s008 220 (espeak's
// durations do not depend on the seed), so frame counts alone cannot place them.
sim::SimulationOptions TenNeutral(const fs::path& out, sim::AudioMode audio, std::uint64_t salt) {
  auto options = SmallSession(out, 10, {Emotion::kNeutral}, Seed() + salt);
  options.audio = audio;
  sim::Simulate(options);
  return options;
}

// An aborted capture as long as the next take: the capture times tell them apart, for the import
// and for prep's sync stage alike (both match by prep/capture_match.h).
TEST(AudioImport, AbortedCaptureAsLongAsTheNextTake) {
  TempDir dir;
  TenNeutral(dir / "s", sim::AudioMode::kSession, 4);
  const fs::path copy = MarkersOnlyCopy(dir / "s", dir / "c");
  ASSERT_EQ(core::TakeInfo::Load(core::TakeInfoPath(copy, "s009-neutral-1")).frames,
            core::TakeInfo::Load(core::TakeInfoPath(copy, "s010-neutral-1")).frames);
  fs::remove_all(copy / "takes" / "s009-neutral-1");
  const prep::AudioImportReport report = prep::ImportAudio(copy, {dir / "s" / "audio" / "session.wav"}, {});
  ExpectAllImported(report, dir / "s", copy, "audio/session.wav", 1e-4);
  EXPECT_EQ(Find(report, "s010-neutral-1").capture, 10);
  ASSERT_EQ(report.files[0].unmatched_captures.size(), 1u);
  EXPECT_EQ(report.files[0].unmatched_captures[0].rfind("capture 9: 229 frames at ", 0), 0u);
  EXPECT_TRUE(report.files[0].warnings.empty()) << report.files[0].warnings[0];
  ExpectPrepSyncs(copy, dir / "s", 5e-5);
}

// A take trimmed in the studio before its audio was imported: found by its whole capture, frame 0
// where the trim put it, and prep syncs it there.
TEST_F(DatSession, ATrimmedTakeIsFoundByItsWholeCapture) {
  const fs::path copy = MarkersOnlyCopy(Original(), dir / "c");
  const std::string id = TakeIds(copy).front();
  core::TakeInfo info = core::TakeInfo::Load(core::TakeInfoPath(copy, id));
  const std::int64_t before = info.frames, kept_first = 30;
  info.frames = before - kept_first - 12;
  *info.capture_start_s += kept_first / info.rate_hz;
  info.AddHistory(core::Stage::kStudioTrim, {{"kept_first", kept_first}, {"kept_last", before - 13},
                                             {"frames_before", before}, {"frames_after", info.frames}});
  info.Save(core::TakeInfoPath(copy, id));
  const prep::AudioImportReport report = prep::ImportAudio(copy, {Recording()}, {});
  const prep::ImportedTake& take = Find(report, id);
  ASSERT_EQ(take.result, prep::ImportedTake::kImported) << take.reason;
  const double scale = 1.0 + 1e-6 * ReadJson(Original() / "truth" / "session.json")["drift_ppm"].get<double>();
  const double truth = TruthOffset(Original(), id) + kept_first / info.rate_hz * scale;
  EXPECT_NEAR(take.frame0_audio_s, truth, 1e-4);
  prep::PrepOptions options;
  options.stages = {prep::Stage::kSync};
  const prep::PrepReport prepared = prep::RunPrep(copy, options);
  for (const auto& t : prepared.takes) {
    ASSERT_TRUE(t.ok) << t.id << ": " << t.error;
    if (t.id == id) {
      EXPECT_NEAR(t.stages["sync"]["offset_s"].get<double>(), truth, 5e-5);
    }
  }
}

TEST_F(DatSession, SameFileTwiceIsFoundInTwoAndNothingChanges) {
  const fs::path copy = MarkersOnlyCopy(Original(), dir / "c");
  const auto before = TakeJsonBytes(copy);
  const prep::AudioImportReport report = prep::ImportAudio(copy, {Recording(), Recording()}, {});
  EXPECT_FALSE(report.ok());
  for (const auto& take : report.takes) {
    EXPECT_EQ(take.result, ImportedTake::kAmbiguous) << take.take_id;
    EXPECT_EQ(take.reason.rfind("found in 2 files: " + Recording().string() + " (capture ", 0), 0u) << take.reason;
  }
  EXPECT_EQ(TakeJsonBytes(copy), before);
  EXPECT_FALSE(fs::exists(copy / "audio"));
}

TEST_F(DatSession, DifferentFileUnderTheSameNameIsRefused) {
  const fs::path copy = MarkersOnlyCopy(Original(), dir / "c");
  fs::create_directories(copy / "audio");
  std::string other = ReadText(Recording());
  other[other.size() / 2] ^= 0x55;
  WriteText(copy / "audio" / "session.wav", other);
  const auto before = TakeJsonBytes(copy);
  const prep::AudioImportReport report = prep::ImportAudio(copy, {Recording()}, {});
  EXPECT_FALSE(report.ok());
  const std::string& error = report.files[0].error;
  EXPECT_NE(error.find("refusing to import " + Recording().string()), std::string::npos) << error;
  EXPECT_NE(error.find((copy / "audio" / "session.wav").string() + " already exists with different bytes"), std::string::npos)
      << error;
  for (const auto& take : report.takes) EXPECT_EQ(take.result, ImportedTake::kRefused) << take.take_id;
  EXPECT_EQ(TakeJsonBytes(copy), before);
  EXPECT_EQ(ReadText(copy / "audio" / "session.wav"), other);
  // The same bytes under that name are simply used.
  fs::copy_file(Recording(), copy / "audio" / "session.wav", fs::copy_options::overwrite_existing);
  const prep::AudioImportReport again = prep::ImportAudio(copy, {Recording()}, {});
  EXPECT_EQ(again.files[0].placement, "already there");
  ExpectAllImported(again, Original(), copy, "audio/session.wav", 1e-4);
}

// Takes with an audio_file are left alone unless replace; the session's own file is "in session".
TEST_F(DatSession, TakesWithAudioAreLeftAloneUnlessReplaced) {
  const fs::path copy = dir / "full";
  fs::copy(Original(), copy, fs::copy_options::recursive);
  const prep::AudioImportReport same = prep::ImportAudio(copy, {copy / "audio" / "session.wav"}, {});
  EXPECT_EQ(same.Count(ImportedTake::kUnchanged), 6);
  EXPECT_EQ(same.files[0].audio_file, "audio/session.wav");
  fs::copy_file(Recording(), dir / "dat.wav");
  const auto before = TakeJsonBytes(copy);
  const prep::AudioImportReport alone = prep::ImportAudio(copy, {dir / "dat.wav"}, {});
  EXPECT_EQ(alone.Count(ImportedTake::kLeftAlone), 6);
  EXPECT_NE(alone.takes[0].reason.find("already has audio_file audio/session.wav (give --replace"), std::string::npos);
  EXPECT_EQ(TakeJsonBytes(copy), before);
  EXPECT_FALSE(fs::exists(copy / "audio" / "dat.wav"));
  prep::AudioImportOptions options;
  options.replace = true;
  options.hard_link = false;
  const prep::AudioImportReport replaced = prep::ImportAudio(copy, {dir / "dat.wav"}, options);
  EXPECT_EQ(replaced.files[0].placement, "copy");
  ExpectAllImported(replaced, Original(), copy, "audio/dat.wav", 1e-4);
  const core::TakeInfo info = core::TakeInfo::Load(core::TakeInfoPath(copy, replaced.takes[0].take_id));
  EXPECT_EQ(info.LastEntry(core::Stage::kAudioImport)->details["replaced"], "audio/session.wav");
  EXPECT_EQ(fs::hard_link_count(copy / "audio" / "dat.wav"), 1u);
}

TEST_F(DatSession, ProgressIsReportedAndCancellingWritesNothing) {
  const fs::path copy = MarkersOnlyCopy(Original(), dir / "c");
  const auto before = TakeJsonBytes(copy);
  JobControl job;
  job.cancel.Cancel();
  EXPECT_THROW(prep::ImportAudio(copy, {Recording()}, {}, job), CancelledError);
  EXPECT_EQ(TakeJsonBytes(copy), before);
  EXPECT_FALSE(fs::exists(copy / "audio"));
  std::vector<std::pair<std::string, double>> events;
  JobControl watched;
  watched.progress = [&](const ProgressEvent& e) { events.push_back({std::string(e.stage), e.fraction}); };
  prep::ImportAudio(copy, {Recording()}, {}, watched);
  ASSERT_GE(events.size(), 3u);
  EXPECT_EQ(events.front(), (std::pair<std::string, double>{"scan session.wav (1/1)", 0.0}));
  EXPECT_EQ(events.back(), (std::pair<std::string, double>{"done", 1.0}));
  for (std::size_t i = 1; i < events.size(); ++i) EXPECT_GE(events[i].second, events[i - 1].second);
}

// A FLAC recording from outside keeps its name under audio/, and prep's sync reads it there.
TEST_F(DatSession, FlacRecordingKeepsItsName) {
  const fs::path copy = MarkersOnlyCopy(Original(), dir / "c");
  io::WriteAudio(io::ReadAudio(Recording()), dir / "dat.flac", io::AudioEncoding::kPcm24);
  const prep::AudioImportReport report = prep::ImportAudio(copy, {dir / "dat.flac"}, {});
  ExpectAllImported(report, Original(), copy, "audio/dat.flac", 1e-4);
  EXPECT_TRUE(fs::exists(copy / "audio" / "dat.flac"));
  ExpectPrepSyncs(copy, Original(), 5e-5);
}

TEST(AudioImport, PerTakeFilesInShuffledOrder) {
  TempDir dir;
  const fs::path original = Simulate(dir / "s", 3, sim::AudioMode::kPerTake, sim::SyncMode::kPulses, 1);
  const fs::path copy = MarkersOnlyCopy(original, dir / "c");
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(original / "audio")) files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  auto rng = Rng(1);
  std::shuffle(files.begin(), files.end(), rng);
  const prep::AudioImportReport report = prep::ImportAudio(copy, files, {});
  EXPECT_TRUE(report.ok());
  ExpectAllImported(report, original, copy, "", 1e-4);
  ExpectPrepSyncs(copy, original, 5e-5);
}

// Without the take names only the sync decides: a take whose frame count no other take shares
// is found in its own file; takes of equal length are reported, not guessed.
TEST(AudioImport, PerTakeFilesWithoutTheirNames) {
  TempDir dir;
  TenNeutral(dir / "s", sim::AudioMode::kPerTake, 2);
  const fs::path copy = MarkersOnlyCopy(dir / "s", dir / "c");
  std::map<std::int64_t, int> lengths;
  std::vector<fs::path> files;
  std::map<std::string, std::string> recording_of;  // take → renamed file
  auto rng = Rng(2);
  std::vector<std::string> ids = TakeIds(copy);
  std::shuffle(ids.begin(), ids.end(), rng);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    ++lengths[core::TakeInfo::Load(core::TakeInfoPath(copy, ids[i])).frames];
    files.push_back(dir / ("rec" + std::to_string(i + 1) + ".wav"));
    fs::copy_file(dir / "s" / "audio" / (ids[i] + ".wav"), files.back());
    recording_of[ids[i]] = "audio/" + files.back().filename().string();
  }
  const prep::AudioImportReport report = prep::ImportAudio(copy, files, {});
  for (const auto& take : report.takes) {
    const std::int64_t frames = core::TakeInfo::Load(core::TakeInfoPath(copy, take.take_id)).frames;
    if (lengths[frames] == 1) {
      EXPECT_EQ(take.result, ImportedTake::kImported) << take.take_id << ": " << take.reason;
      EXPECT_EQ(take.audio_file, recording_of[take.take_id]);
    } else {
      EXPECT_EQ(take.result, ImportedTake::kAmbiguous) << take.take_id;
      EXPECT_NE(take.reason.find("equally good matches disagree: "), std::string::npos) << take.reason;
      EXPECT_FALSE(core::TakeInfo::Load(core::TakeInfoPath(copy, take.take_id)).audio_file.has_value());
    }
  }
  EXPECT_EQ(report.Count(ImportedTake::kImported), 5);   // 227, 222, 239, 240, 244 frames
  EXPECT_EQ(report.Count(ImportedTake::kAmbiguous), 5);  // 3 × 229, 2 × 220
  EXPECT_FALSE(report.ok());
}

TEST(AudioImport, LtcSessionRecording) {
  TempDir dir;
  const fs::path original = Simulate(dir / "s", 2, sim::AudioMode::kSession, sim::SyncMode::kLtc, 3);
  const fs::path copy = MarkersOnlyCopy(original, dir / "c");
  const prep::AudioImportReport report = prep::ImportAudio(copy, {original / "audio" / "session.wav"}, {});
  EXPECT_TRUE(report.ok());
  EXPECT_EQ(report.files[0].mode, prep::SyncOptions::kLtc);
  ExpectAllImported(report, original, copy, "audio/session.wav", 1e-3);
  for (const auto& take : report.takes) EXPECT_EQ(take.mode, "LTC");
  ExpectPrepSyncs(copy, original, 1e-4);
}

// --- The matching rule ----------------------------------------------------------------------

// Takes 0, 1, 2 at tracker 10, 20, 31 s; the recorder started 100 s earlier and runs `ppm` fast.
std::vector<prep::MatchCandidate> Candidates(double ppm, const std::vector<std::pair<int, double>>& take_capture_start) {
  std::vector<prep::MatchCandidate> out;
  for (std::size_t c = 0; c < take_capture_start.size(); ++c) {
    const auto [take, tracker_s] = take_capture_start[c];
    out.push_back({take, static_cast<int>(c), 100 + tracker_s * (1 + 1e-6 * ppm)});
  }
  return out;
}

TEST(MatchCaptures, AbortedCaptureOfTheSameLengthIsToldApartByTheTimes) {
  const std::vector<double> starts = {10, 20, 31};
  // Capture 0 (aborted, 4 s before take 0) has take 0's frame count, so it is a candidate too.
  const auto candidates = Candidates(5, {{0, 6}, {0, 10}, {1, 20}, {2, 31}});
  const prep::FileMatch match = prep::MatchCaptures(starts, candidates, {});
  EXPECT_EQ(match.chosen, (std::vector<int>{1, 2, 3}));
  for (const auto& r : match.rivals) EXPECT_TRUE(r.empty());
  // The order the candidates come in does not matter.
  std::vector<prep::MatchCandidate> reversed(candidates.rbegin(), candidates.rend());
  EXPECT_EQ(prep::MatchCaptures(starts, reversed, {}).chosen, (std::vector<int>{2, 1, 0}));
}

TEST(MatchCaptures, DriftWithinTheAllowanceOnly) {
  // An hour apart: 150 ppm is 0.54 s and allowed; 400 ppm (1.44 s) is not, and one take drops out.
  const std::vector<double> starts = {10, 3610};
  EXPECT_EQ(prep::MatchCaptures(starts, Candidates(150, {{0, 10}, {1, 3610}}), {}).chosen, (std::vector<int>{0, 1}));
  const prep::FileMatch off = prep::MatchCaptures(starts, Candidates(400, {{0, 10}, {1, 3610}}), {});
  EXPECT_EQ(off.chosen, (std::vector<int>{-1, -1}));  // each alone is as good as the other: both undecided
  EXPECT_EQ(off.rivals[0].size(), 2u);
  EXPECT_EQ(off.rivals[1].size(), 2u);
}

TEST(MatchCaptures, TiesAreReportedUnlessTheFileIsNamedAfterOne) {
  // One capture that fits takes 0 and 2 (same length), nothing to tell them apart.
  const std::vector<double> starts = {10, 20, 31};
  const std::vector<prep::MatchCandidate> candidates = {{0, 0, 50}, {2, 0, 50}};
  const prep::FileMatch tie = prep::MatchCaptures(starts, candidates, {});
  EXPECT_EQ(tie.chosen, (std::vector<int>{-1, -1, -1}));
  auto sorted = [](std::vector<int> r) { return std::sort(r.begin(), r.end()), r; };
  EXPECT_EQ(sorted(tie.rivals[0]), (std::vector<int>{-1, 0}));
  EXPECT_EQ(sorted(tie.rivals[2]), (std::vector<int>{-1, 1}));
  EXPECT_TRUE(tie.rivals[1].empty());
  prep::MatchRule named;
  named.preferred_take = 2;
  EXPECT_EQ(prep::MatchCaptures(starts, candidates, named).chosen, (std::vector<int>{-1, -1, 1}));
}

TEST(MatchCaptures, FixedLengthCapturesOfALongSession) {
  // 300 captures of the same length (fixed-length trials), seeded pauses, 5 ppm: every candidate
  // pairs every take with every capture, and only the times decide.
  auto rng = Rng(7);
  std::uniform_real_distribution<double> pause(1.5, 4.0);
  std::vector<double> starts;
  for (double t = 5; starts.size() < 300; t += 5 + pause(rng)) starts.push_back(t);
  std::vector<prep::MatchCandidate> candidates;
  for (int take = 0; take < 300; ++take)
    for (int capture = 0; capture < 300; ++capture)
      candidates.push_back({take, capture, 42 + starts[static_cast<std::size_t>(capture)] * (1 + 5e-6)});
  const prep::FileMatch match = prep::MatchCaptures(starts, candidates, {});
  for (int take = 0; take < 300; ++take) {
    ASSERT_GE(match.chosen[static_cast<std::size_t>(take)], 0) << take;
    EXPECT_EQ(candidates[static_cast<std::size_t>(match.chosen[static_cast<std::size_t>(take)])].capture, take);
  }
}

TEST(AudioImportOptions, CheckNamesTheField) {
  prep::AudioImportOptions options;
  options.max_drift_ppm = -1;
  try {
    options.Check();
    FAIL() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_STREQ(e.what(), "audio_import.max_drift_ppm = -1 must be in [0, 10000]");
  }
  options = {};
  options.tolerance_ms = 0;
  EXPECT_THROW(options.Check(), OptionsError);
  TempDir dir;
  EXPECT_THROW(prep::ImportAudio(dir.path(), {}, {}), Error);  // no session.json
}

}  // namespace
}  // namespace facecap::test
