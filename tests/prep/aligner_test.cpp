// The Montreal Forced Aligner round trip on a simulated session: the export's layout (speaker
// folder, a mono 16-bit wav per take equal to prep's own audio cut, the prompt as .lab, the
// manifest), then TextGrids laid out exactly as MFA writes them (OUT/<speaker>/<take-id>.TextGrid,
// long format, tiers words/phones, silence as "", times of the exported wav) made from the
// simulator's truth, read back by prep into the corpus within 1 ms; MFA's IPA phones with tone
// letters and aspiration; and every refusal: a non-empty folder, a wrong duration, a missing file,
// a missing manifest, a take changed since the export, a skipped take.
#include "prep/aligner_export.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <iostream>
#include <map>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/file_util.h"
#include "core/io/textgrid.h"
#include "core/take_info.h"
#include "prep/corpus_reader.h"
#include "prep/labels_stage.h"
#include "prep/pipeline.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;
using prep::AlignerManifest;
using test::TempDir;

std::string ErrorOf(const std::function<void()>& body) {
  try {
    body();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

class Aligner : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    base_ = new TempDir();
    sim::Simulate(test::SmallSession(base_->path() / "session", 2, {core::Emotion::kNeutral, core::Emotion::kAngry},
                                      test::Seed()));
  }
  static void TearDownTestSuite() {
    delete base_;
    base_ = nullptr;
  }
  // Each test works on its own copy, so a test that edits a take leaves the others alone.
  void SetUp() override { fs::copy(base_->path() / "session", Session(), fs::copy_options::recursive); }
  fs::path Session() const { return dir_ / "session"; }

  prep::AlignerExportSummary Export(const fs::path& out, core::PhoneSet set = core::PhoneSet::kEspeakSwedish) const {
    prep::AlignerExportOptions options;
    options.out_dir = out;
    options.phone_set = set;  // the simulator's truth is in espeak mnemonics
    options.threads = 2;
    return prep::ExportForAligner(Session(), options);
  }

  // What MFA writes for one exported take, made from the truth (take time): every boundary placed
  // in the exported wav's time through the true clock (sync.json), pauses as MFA's "", xmax the
  // wav's duration. `prefix` gives MFA's multi-speaker tier names ("<speaker> - phones").
  core::Annotation MfaOutputFromTruth(const prep::AlignerTake& take, const std::string& prefix = "") const {
    const auto truth = io::ReadTextGrid(Session() / "truth" / take.id / "phones.TextGrid");
    const auto sync = test::ReadJson(Session() / "truth" / take.id / "sync.json");
    const double offset = sync["offset_s"].get<double>(), scale = 1 + 1e-6 * sync["drift_ppm"].get<double>();
    const double file_start = static_cast<double>(take.first_sample) / take.audio_rate_hz;
    const double end = take.wav_duration_s();
    core::Annotation out;
    out.end_s = end;
    for (const char* name : {"words", "phones"}) {
      core::LabelTier tier{prefix + name, core::TierKind::kInterval, 0.0, end, {}, {}};
      for (const auto& i : truth.FindTier(name)->intervals) {
        // MFA's tiers start at 0 and end at xmax, whatever the rounding of the cut.
        const double start = tier.intervals.empty() ? 0.0 : std::max(0.0, offset + i.start_s * scale - file_start);
        const double stop = std::min(end, offset + i.end_s * scale - file_start);
        if (stop > start) tier.intervals.push_back({start, stop, i.label == "_" ? "" : i.label});
      }
      tier.intervals.back().end_s = end;
      out.tiers.push_back(tier);
    }
    return out;
  }

  // MFA's output folder for `summary`, with the manifest copied beside it as docs/aligner.md says.
  fs::path WriteMfaOutput(const prep::AlignerExportSummary& summary, bool copy_manifest = true) const {
    const fs::path out = dir_ / "mfa_out";
    fs::create_directories(out / summary.speaker);
    for (const auto& take : summary.takes)
      io::WriteTextGrid(MfaOutputFromTruth(take, take.id == summary.takes.back().id ? summary.speaker + " - " : ""),
                        out / summary.speaker / (take.id + ".TextGrid"));
    if (copy_manifest) fs::copy_file(summary.manifest, out / prep::kAlignerManifestName);
    return out;
  }

  prep::PrepReport Prep(const fs::path& labels) const {
    prep::PrepOptions options;
    options.labels.labels_dir = labels;
    options.export_split.test_sentences_per_emotion = 1;
    options.threads = 2;
    return prep::RunPrep(Session(), options);
  }

  static prep::SessionContext Context(const fs::path& session) {
    prep::SessionContext context;
    context.session_dir = session;
    context.info = core::SessionInfo::Load(session / "session.json");
    context.visemes = core::VisemeMap::Default();
    return context;
  }
  // A take as the labels stage sees it without sync (the manifest's fit places it).
  static prep::PrepTake Take(const fs::path& session, const std::string& id) {
    prep::PrepTake take;
    take.id = id;
    take.take_dir = session / "takes" / id;
    take.info = core::TakeInfo::Load(take.take_dir / "take.json");
    return take;
  }

  static TempDir* base_;
  TempDir dir_;
};
TempDir* Aligner::base_ = nullptr;

TEST_F(Aligner, ExportIsTheLayoutMfaReadsAndPrepsOwnCut) {
  std::map<std::string, std::string> before;
  for (const auto& id : prep::SelectPrepTakes(Session(), {}))
    before[id] = test::ReadText(Session() / "takes" / id / "take.json");
  const auto started = std::chrono::steady_clock::now();
  const prep::AlignerExportSummary summary = Export(dir_ / "corpus");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  std::cout << "export of " << summary.takes.size() << " takes: " << seconds * 1000 << " ms\n";

  // The session is read only: take.json files as they were, no audio cut written into it.
  for (const auto& [id, text] : before) {
    EXPECT_EQ(test::ReadText(Session() / "takes" / id / "take.json"), text) << id;
    EXPECT_FALSE(fs::exists(Session() / "takes" / id / "audio.wav")) << id;
  }
  EXPECT_EQ(summary.speaker, "simulated_actor_seed_" + std::to_string(test::Seed()));
  ASSERT_EQ(summary.takes.size(), 4u);
  EXPECT_TRUE(summary.skipped.empty());
  const AlignerManifest manifest = AlignerManifest::Load(dir_ / "corpus" / prep::kAlignerManifestName);
  EXPECT_TRUE(manifest.complete);
  EXPECT_EQ(manifest.session, "session");
  EXPECT_EQ(manifest.speaker, summary.speaker);
  EXPECT_EQ(manifest.phone_set, core::PhoneSet::kEspeakSwedish);
  EXPECT_EQ(manifest.speech_channel, 0);
  // Capture order, as prep.
  std::vector<std::string> ids;
  for (const auto& take : manifest.takes) ids.push_back(take.id);
  EXPECT_EQ(ids, prep::SelectPrepTakes(Session(), {}));
  // Only the speaker folder and the manifest; in it a .wav and a .lab per take.
  std::size_t entries = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir_ / "corpus")) entries += entry.is_regular_file() ? 1 : 0;
  EXPECT_EQ(entries, 1 + 2 * summary.takes.size());

  // Prep's own cut (takes/<id>/audio.wav, all channels) against the exported speech channel.
  prep::PrepOptions sync_only;
  sync_only.stages = {prep::Stage::kSync};
  for (const auto& report : prep::RunPrep(Session(), sync_only).takes) ASSERT_TRUE(report.ok) << report.error;
  double worst = 0;
  for (const auto& take : manifest.takes) {
    EXPECT_EQ(take.wav, summary.speaker + "/" + take.id + ".wav");
    const core::TakeInfo info = core::TakeInfo::Load(Session() / "takes" / take.id / "take.json");
    EXPECT_EQ(test::ReadText(dir_ / "corpus" / take.lab), info.text + "\n");
    EXPECT_EQ(take.text, info.text);
    EXPECT_EQ(take.audio_file, "audio/session.wav");
    EXPECT_EQ(take.frames, info.frames);
    const core::AudioTrack wav = io::ReadAudio(dir_ / "corpus" / take.wav);
    const core::AudioTrack cut = io::ReadAudio(Session() / "takes" / take.id / "audio.wav");
    EXPECT_EQ(wav.channel_count(), 1);
    EXPECT_EQ(wav.rate_hz, 48000.0);
    EXPECT_EQ(cut.channel_count(), 2);
    ASSERT_EQ(wav.frame_count(), cut.frame_count()) << take.id;
    EXPECT_EQ(wav.frame_count(), take.samples);
    const auto* entry = info.LastEntry(core::Stage::kSync, "first_sample");  // prep's cut
    ASSERT_NE(entry, nullptr);
    EXPECT_EQ(entry->details["first_sample"].get<std::int64_t>(), take.first_sample);
    EXPECT_NEAR(take.wav_duration_s(), take.duration_s(), 1e-3);
    // 16-bit PCM of the float cut: within one quantisation step.
    for (std::int64_t s = 0; s < wav.frame_count(); ++s)
      worst = std::max(worst, static_cast<double>(std::abs(wav.samples(s, 0) - cut.samples(s, 0))));
  }
  std::cout << "exported speech vs prep's cut: max |difference| " << worst << " (1 LSB = " << 1.0 / 32768 << ")\n";
  EXPECT_LE(worst, 1.0 / 32768);
}

TEST_F(Aligner, MfaOutputReachesTheCorpusInTakeTimeWithin1ms) {
  const prep::AlignerExportSummary summary = Export(dir_ / "corpus");
  const fs::path out = WriteMfaOutput(summary);
  const prep::PrepReport report = Prep(out);
  ASSERT_EQ(report.takes.size(), 4u);
  for (const auto& take : report.takes) {
    ASSERT_TRUE(take.ok) << take.id << ": " << take.failed_stage << ": " << take.error;
    EXPECT_EQ(fs::path(take.stages["labels"]["source"].get<std::string>()), out / summary.speaker / (take.id + ".TextGrid"));
    const auto info = core::TakeInfo::Load(Session() / "takes" / take.id / "take.json");
    const auto* labels = info.LastEntry(core::Stage::kLabels);
    ASSERT_NE(labels, nullptr);
    EXPECT_EQ(labels->details["time_base"], "take");
    EXPECT_EQ(labels->details["phone_set"], "espeak-sv");
    // The last take's tiers carry MFA's multi-speaker names.
    EXPECT_EQ(labels->details["phone_tier"],
              take.id == summary.takes.back().id ? summary.speaker + " - phones" : std::string("phones"));
  }
  const prep::Corpus corpus = prep::ReadCorpus(report.corpus);
  ASSERT_EQ(corpus.utterances.size(), 4u);
  const auto pause = [](const std::string& label) { return label.empty() || label == "_"; };
  double worst = 0;
  for (const auto& utterance : corpus.utterances) {
    const auto truth = io::ReadTextGrid(Session() / "truth" / utterance.id / "phones.TextGrid");
    std::vector<core::Interval> expected;
    for (const auto& i : truth.FindTier("phones")->intervals)
      if (!pause(i.label)) expected.push_back(i);
    std::vector<prep::CorpusSegment> got;
    for (const auto& s : utterance.phones)
      if (!pause(s.label)) got.push_back(s);
    ASSERT_EQ(got.size(), expected.size()) << utterance.id;
    for (std::size_t k = 0; k < got.size(); ++k) {
      EXPECT_EQ(got[k].label, expected[k].label) << utterance.id << " phone " << k;
      worst = std::max({worst, std::abs(got[k].start_s - expected[k].start_s), std::abs(got[k].end_s - expected[k].end_s)});
    }
    EXPECT_NEAR(utterance.phones.back().end_s, static_cast<double>(utterance.frames()) / corpus.fps, 1e-9);
    // No slivers where the wav's sample rounding and drift meet the take's edges.
    EXPECT_EQ(utterance.phones.front().start_s, 0.0);
    for (const auto* tier : {&utterance.phones, &utterance.visemes})
      for (const auto& s : *tier) EXPECT_GE(s.end_s - s.start_s, 1e-3) << utterance.id << " " << s.label << " at " << s.start_s;
  }
  std::cout << "MFA-layout labels vs truth: max boundary error " << worst * 1e3 << " ms\n";
  EXPECT_LE(worst, 0.001);
}

TEST_F(Aligner, MfaIpaPhonesWithToneLettersAndAspirationMapToVisemes) {
  const prep::AlignerExportSummary summary = Export(dir_ / "corpus", core::PhoneSet::kIpa);
  const prep::AlignerTake& exported = summary.takes.front();
  const fs::path out = dir_ / "mfa_out";
  fs::create_directories(out / summary.speaker);
  fs::copy_file(summary.manifest, out / prep::kAlignerManifestName);
  // As MFA writes it: UTF-8, long format; "pʰɑː˥˧ʂ" and an out-of-dictionary word as spn.
  const double d = exported.wav_duration_s();
  struct Row {
    double start, end;
    const char* text;
  };
  const auto tier = [&](const char* name, const std::vector<Row>& rows) {
    std::string text = std::string("        class = \"IntervalTier\"\n        name = \"") + name +
                       "\"\n        xmin = 0\n        xmax = " + io::FormatDouble(d) +
                       "\n        intervals: size = " + std::to_string(rows.size()) + "\n";
    for (std::size_t i = 0; i < rows.size(); ++i)
      text += "        intervals [" + std::to_string(i + 1) + "]:\n            xmin = " + io::FormatDouble(rows[i].start) +
             "\n            xmax = " + io::FormatDouble(rows[i].end) + "\n            text = \"" + rows[i].text + "\"\n";
    return text;
  };
  const std::string grid =
      "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = 0\nxmax = " + io::FormatDouble(d) +
      "\ntiers? <exists>\nsize = 2\nitem []:\n    item [1]:\n" +
      tier("words", {{0, 0.1 * d, ""}, {0.1 * d, 0.25 * d, "par"}, {0.25 * d, 0.9 * d, "<unk>"}, {0.9 * d, d, ""}}) +
      "    item [2]:\n" +
      tier("phones", {{0, 0.1 * d, ""}, {0.1 * d, 0.15 * d, "pʰ"}, {0.15 * d, 0.2 * d, "ɑː˥˧"},
                      {0.2 * d, 0.25 * d, "ʂ"}, {0.25 * d, 0.9 * d, "spn"}, {0.9 * d, d, ""}});
  test::WriteText(out / summary.speaker / (exported.id + ".TextGrid"), grid);

  prep::LabelsOptions options;
  options.labels_dir = out;
  prep::PrepTake take = Take(Session(), exported.id);
  const prep::LabelsSummary result = prep::RunLabels(take, Context(Session()), options);
  EXPECT_EQ(result.time_base, prep::LabelTimeBase::kTake);
  EXPECT_EQ(result.phone_set, core::PhoneSet::kIpa);
  EXPECT_EQ(result.phones, 3);
  std::vector<std::string> visemes;
  for (const auto& i : take.labels.FindTier("visemes")->intervals) visemes.push_back(i.label);
  EXPECT_EQ(visemes, (std::vector<std::string>{"sil", "PBM", "AA", "RETRO", "sil", "sil"}));
  // Phones stay as the aligner wrote them.
  EXPECT_EQ(take.labels.FindTier("phones")->intervals[2].label, "ɑː˥˧");
  ASSERT_EQ(result.warnings.size(), 1u);
  EXPECT_NE(result.warnings[0].find("1 word(s) aligned as \"spn\""), std::string::npos) << result.warnings[0];
  EXPECT_NE(result.warnings[0].find("<unk>"), std::string::npos) << result.warnings[0];
  // No sync run: the manifest's fit placed it, up to the start's rounding (< half a sample).
  EXPECT_NEAR(take.labels.FindTier("phones")->intervals[1].start_s, 0.1 * d, 1.0 / 48000);
}

// Every phone of MFA's swedish_mfa dictionary (3.0.0's list, with 2.0.0's "l", "oː˩", "ɑː˩")
// maps to a speech viseme through the ipa table, tone letters and aspiration ignored.
TEST_F(Aligner, EverySwedishMfaPhoneMaps) {
  const std::vector<std::string> phones = {
      "a", "a˥˧", "a˥˩", "a˧˩", "a˩", "b", "d̪", "eː", "eː˥˧", "eː˥˩", "eː˧˩", "eː˩", "f", "h", "iː", "iː˥˧",
      "iː˥˩", "iː˧˩", "j", "k", "kʰ", "l̪", "l", "m", "n̪", "oː", "oː˥˧", "oː˥˩", "oː˧˩", "oː˩", "p", "pʰ", "r",
      "s̪", "t̪", "t̪ʰ", "uː", "uː˥˧", "uː˥˩", "uː˧˩", "yː", "yː˥˧", "yː˥˩", "yː˧˩", "yː˩", "øː", "øː˥˧", "øː˥˩",
      "øː˧˩", "øː˩", "ŋ", "œ", "œ˥˩", "œ˧˩", "ɑː", "ɑː˥˧", "ɑː˥˩", "ɑː˧˩", "ɑː˩", "ɔ", "ɔ˥˧", "ɔ˥˩", "ɔ˧˩", "ɔ˩",
      "ɕ", "ɖ", "ɛ", "ɛː", "ɛː˥˧", "ɛː˥˩", "ɛː˧˩", "ɛ˥˧", "ɛ˥˩", "ɛ˧˩", "ɛ˩", "ɡ", "ɧ", "ɪ", "ɪ˥˧", "ɪ˥˩",
      "ɪ˧˩", "ɪ˩", "ɭ", "ɳ", "ɵ", "ɵ˥˧", "ɵ˥˩", "ɵ˧˩", "ɵ˩", "ʂ", "ʈ", "ʈʰ", "ʉː", "ʉː˥˧", "ʉː˥˩", "ʉː˧˩", "ʊ",
      "ʊ˥˩", "ʊ˧˩", "ʊ˩", "ʋ", "ʏ", "ʏ˥˧", "ʏ˥˩", "ʏ˧˩", "ʏ˩"};
  const prep::AlignerExportSummary summary = Export(dir_ / "corpus", core::PhoneSet::kIpa);
  const prep::AlignerTake& exported = summary.takes.front();
  const double d = exported.wav_duration_s(), step = d / static_cast<double>(phones.size() + 2);
  core::Annotation grid;
  grid.end_s = d;
  core::LabelTier words{"words", core::TierKind::kInterval, 0, d, {{step, d - step, "ord"}}, {}};
  core::LabelTier tier{"phones", core::TierKind::kInterval, 0, d, {}, {}};
  for (std::size_t k = 0; k < phones.size(); ++k)
    tier.intervals.push_back({step * static_cast<double>(k + 1), step * static_cast<double>(k + 2), phones[k]});
  grid.tiers = {words, tier};
  const fs::path out = dir_ / "mfa_out";
  fs::create_directories(out / summary.speaker);
  fs::copy_file(summary.manifest, out / prep::kAlignerManifestName);
  io::WriteTextGrid(grid, out / summary.speaker / (exported.id + ".TextGrid"));
  prep::LabelsOptions options;
  options.labels_dir = out;
  prep::PrepTake take = Take(Session(), exported.id);
  const prep::LabelsSummary result = prep::RunLabels(take, Context(Session()), options);
  EXPECT_EQ(result.phones, static_cast<int>(phones.size()));  // none fell to silence
  std::map<std::string, std::string> viseme_of;
  const auto& mapped = take.labels.FindTier("phones")->intervals;
  const auto& visemes = take.labels.FindTier("visemes")->intervals;
  ASSERT_EQ(mapped.size(), visemes.size());
  for (std::size_t k = 0; k < mapped.size(); ++k) viseme_of[mapped[k].label] = visemes[k].label;
  EXPECT_EQ(viseme_of["t̪ʰ"], "TDN");
  EXPECT_EQ(viseme_of["ʈʰ"], "RETRO");
  EXPECT_EQ(viseme_of["ɛː˧˩"], "EE");
  EXPECT_EQ(viseme_of["ʉː˥˩"], "UH");
  EXPECT_EQ(viseme_of["ɧ"], "SJ");
  EXPECT_EQ(viseme_of["ɕ"], "TJ");
  EXPECT_EQ(viseme_of["ɑː˩"], "AA");
  EXPECT_EQ(viseme_of["ʊ˩"], "OU");
}

TEST_F(Aligner, WrongDurationOrMissingFileNamesTheTakeAndTheFile) {
  const prep::AlignerExportSummary summary = Export(dir_ / "corpus");
  const fs::path out = WriteMfaOutput(summary);
  const prep::AlignerTake& shortened = summary.takes[0];
  const prep::AlignerTake& missing = summary.takes[1];
  core::Annotation grid = MfaOutputFromTruth(shortened);
  grid.end_s = 2.5;  // another take's length
  for (auto& tier : grid.tiers) {
    std::erase_if(tier.intervals, [](const core::Interval& i) { return i.start_s >= 2.5; });
    tier.intervals.back().end_s = tier.end_s = 2.5;
  }
  io::WriteTextGrid(grid, out / summary.speaker / (shortened.id + ".TextGrid"));
  fs::remove(out / summary.speaker / (missing.id + ".TextGrid"));

  const prep::PrepReport report = Prep(out);
  for (const auto& take : report.takes) {
    if (take.id == shortened.id) {
      EXPECT_FALSE(take.ok);
      EXPECT_EQ(take.failed_stage, "labels");
      for (const std::string& part : {shortened.id, shortened.id + ".TextGrid", std::string("xmax 2.5 s"),
                                      "take's duration " + io::FormatDouble(shortened.duration_s()) + " s"})
        EXPECT_NE(take.error.find(part), std::string::npos) << part << " in " << take.error;
    } else if (take.id == missing.id) {
      EXPECT_FALSE(take.ok);
      EXPECT_EQ(take.failed_stage, "labels");
      EXPECT_NE(take.error.find(summary.speaker + "/" + missing.id + ".TextGrid"), std::string::npos) << take.error;
      EXPECT_NE(take.error.find("could not align"), std::string::npos) << take.error;
    } else {
      EXPECT_TRUE(take.ok) << take.id << ": " << take.error;
    }
  }
}

TEST_F(Aligner, TakeTimeIsNeverGuessedWithoutTheManifest) {
  const prep::AlignerExportSummary summary = Export(dir_ / "corpus");
  const fs::path out = WriteMfaOutput(summary, /*copy_manifest=*/false);
  const auto context = Context(Session());
  prep::PrepTake take = Take(Session(), summary.takes[0].id);
  take.audio_offset_s = summary.takes[0].offset_s;  // synced: the per-recording rule could apply
  take.audio_file = summary.takes[0].audio_file;
  prep::LabelsOptions options;
  options.labels_dir = out;
  std::string error = ErrorOf([&] { prep::RunLabels(take, context, options); });
  EXPECT_NE(error.find("holds no facecap_aligner.json"), std::string::npos) << error;
  EXPECT_NE(error.find(summary.speaker + "/" + take.id + ".TextGrid"), std::string::npos) << error;
  // The speaker folder itself (flat <take-id>.TextGrid files) is refused, not read as audio time.
  fs::copy_file(summary.manifest, out / prep::kAlignerManifestName);
  options.labels_dir = out / summary.speaker;
  error = ErrorOf([&] { prep::RunLabels(take, context, options); });
  EXPECT_NE(error.find("is a speaker folder of an aligner output"), std::string::npos) << error;
  // The export folder passed by mistake.
  options.labels_dir = dir_ / "corpus";
  error = ErrorOf([&] { prep::RunLabels(take, context, options); });
  EXPECT_NE(error.find("this is the export folder itself"), std::string::npos) << error;
  // A take changed since the export (trimmed): its times no longer fit.
  options.labels_dir = out;
  take.info.frames -= 30;
  error = ErrorOf([&] { prep::RunLabels(take, context, options); });
  EXPECT_NE(error.find("changed since"), std::string::npos) << error;
  // An unfinished export.
  AlignerManifest manifest = AlignerManifest::Load(out / prep::kAlignerManifestName);
  manifest.complete = false;
  test::WriteText(out / prep::kAlignerManifestName, manifest.ToJsonText());
  take.info.frames += 30;
  error = ErrorOf([&] { prep::RunLabels(take, context, options); });
  EXPECT_NE(error.find("did not finish"), std::string::npos) << error;
  // A manifest with a wrongly typed field names it.
  std::string text = test::ReadText(summary.manifest);
  text.replace(text.find("\"first_sample\": "), 16, "\"first_sample\": \"x\", \"was\": ");
  test::WriteText(out / prep::kAlignerManifestName, text);
  error = ErrorOf([&] { prep::RunLabels(take, context, options); });
  EXPECT_NE(error.find("takes[0].first_sample"), std::string::npos) << error;
}

TEST_F(Aligner, TakesWithoutAudioOrTextAreSkippedByName) {
  const auto ids = prep::SelectPrepTakes(Session(), {});
  core::TakeInfo silent = core::TakeInfo::Load(core::TakeInfoPath(Session(), ids[1]));
  silent.text = "  ";
  silent.Save(core::TakeInfoPath(Session(), ids[1]));
  core::TakeInfo deaf = core::TakeInfo::Load(core::TakeInfoPath(Session(), ids[2]));
  deaf.audio_file.reset();
  deaf.Save(core::TakeInfoPath(Session(), ids[2]));
  const prep::AlignerExportSummary summary = Export(dir_ / "corpus");
  EXPECT_EQ(summary.takes.size(), 2u);
  ASSERT_EQ(summary.skipped.size(), 2u);
  EXPECT_EQ(summary.skipped[0].id, ids[1]);
  EXPECT_NE(summary.skipped[0].reason.find("no prompt text"), std::string::npos) << summary.skipped[0].reason;
  EXPECT_EQ(summary.skipped[1].id, ids[2]);
  EXPECT_NE(summary.skipped[1].reason.find("no audio_file"), std::string::npos) << summary.skipped[1].reason;
  EXPECT_FALSE(fs::exists(dir_ / "corpus" / summary.speaker / (ids[1] + ".wav")));
  // Prep names the reason for the take that has audio but was not exported.
  const fs::path out = WriteMfaOutput(summary);
  prep::LabelsOptions options;
  options.labels_dir = out;
  prep::PrepTake take = Take(Session(), ids[1]);
  const std::string error = ErrorOf([&] { prep::RunLabels(take, Context(Session()), options); });
  EXPECT_NE(error.find("not exported for the aligner"), std::string::npos) << error;
  EXPECT_NE(error.find("no prompt text"), std::string::npos) << error;
}

TEST_F(Aligner, NeverWritesIntoAFolderItDidNotWrite) {
  // A folder with a user's file.
  fs::create_directories(dir_ / "busy");
  test::WriteText(dir_ / "busy" / "notes.txt", "mine");
  std::string error = ErrorOf([&] { Export(dir_ / "busy"); });
  EXPECT_NE(error.find("is not empty"), std::string::npos) << error;
  EXPECT_NE(error.find((dir_ / "busy").string()), std::string::npos) << error;
  EXPECT_EQ(test::ReadText(dir_ / "busy" / "notes.txt"), "mine");
  EXPECT_FALSE(fs::exists(dir_ / "busy" / prep::kAlignerManifestName));
  // The session's own folders.
  EXPECT_NE(ErrorOf([&] { Export(Session() / "labels" / "mfa"); }).find("inside the session's labels/"), std::string::npos);
  // An earlier export of this session is replaced; a file of a take no longer exported goes.
  const prep::AlignerExportSummary first = Export(dir_ / "corpus");
  prep::AlignerExportOptions subset;
  subset.out_dir = dir_ / "corpus";
  subset.take_ids = {first.takes[0].id};
  const prep::AlignerExportSummary second = prep::ExportForAligner(Session(), subset);
  EXPECT_EQ(second.takes.size(), 1u);
  EXPECT_EQ(second.removed.size(), 6u);
  EXPECT_FALSE(fs::exists(dir_ / "corpus" / first.takes[1].wav));
  EXPECT_TRUE(fs::exists(dir_ / "corpus" / first.takes[0].wav));
  // …but not when a user's file lies in it, nor when it is another session's.
  test::WriteText(dir_ / "corpus" / first.speaker / "extra.wav", "x");
  error = ErrorOf([&] { Export(dir_ / "corpus"); });
  EXPECT_NE(error.find("files it did not write"), std::string::npos) << error;
  EXPECT_NE(error.find("extra.wav"), std::string::npos) << error;
  fs::remove(dir_ / "corpus" / first.speaker / "extra.wav");
  fs::copy(Session(), dir_ / "other", fs::copy_options::recursive);
  prep::AlignerExportOptions other;
  other.out_dir = dir_ / "corpus";
  error = ErrorOf([&] { prep::ExportForAligner(dir_ / "other", other); });
  EXPECT_NE(error.find("another session"), std::string::npos) << error;
}

TEST_F(Aligner, ReportsProgressAndStopsWhenCancelledBeforeWriting) {
  prep::AlignerExportOptions options;
  options.out_dir = dir_ / "corpus";
  std::vector<double> fractions;
  JobControl job;
  job.progress = [&](const ProgressEvent& event) { fractions.push_back(event.fraction); };
  const auto summary = prep::ExportForAligner(Session(), options, job);
  ASSERT_GE(fractions.size(), summary.takes.size() + 2);  // sync fit, each take, done
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);
  // Takes finish in any order on the worker threads, so only the range is fixed.
  for (const double f : fractions) EXPECT_TRUE(f >= 0 && f <= 1) << f;
  JobControl cancelled;
  cancelled.cancel.Cancel();
  options.out_dir = dir_ / "never";
  EXPECT_THROW(prep::ExportForAligner(Session(), options, cancelled), CancelledError);
  EXPECT_FALSE(fs::exists(dir_ / "never"));
}

TEST(AlignerNames, SpeakerFolderIsSafe) {
  EXPECT_EQ(prep::SpeakerFolderName("simulated actor (seed 3)", "s"), "simulated_actor_seed_3");
  EXPECT_EQ(prep::SpeakerFolderName("Åsa Öberg", "s"), "Åsa_Öberg");
  EXPECT_EQ(prep::SpeakerFolderName("../..", "actor01-2026"), "actor01-2026");
  EXPECT_EQ(prep::SpeakerFolderName("  ", ".hidden/x"), "hidden_x");
  EXPECT_EQ(prep::SpeakerFolderName("", ""), "speaker");
  EXPECT_EQ(prep::SpeakerFolderName(std::string(100, 'a'), "s").size(), 64u);
}

TEST(AlignerOptions, CheckNamesTheField) {
  prep::AlignerExportOptions options;
  EXPECT_NE(ErrorOf([&] { options.Check(); }).find("aligner_export.out_dir"), std::string::npos);
  options.out_dir = "x";
  options.threads = -1;
  EXPECT_NE(ErrorOf([&] { options.Check(); }).find("aligner_export.threads = -1"), std::string::npos);
  options.threads = 0;
  options.take_ids = {"a", "a"};
  EXPECT_NE(ErrorOf([&] { options.Check(); }).find("aligner_export.take_ids = a is named twice"), std::string::npos);
  prep::LabelsOptions labels;
  labels.max_duration_mismatch_s = -1;
  EXPECT_NE(ErrorOf([&] { labels.Check(); }).find("labels.max_duration_mismatch_s = -1"), std::string::npos);
}

}  // namespace
}  // namespace facecap
