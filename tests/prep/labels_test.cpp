// The labels stage on a simulated session: aligner output in every supported format mapped into
// take time (against the truth transcription), phone sets, tier naming and every error path.
#include "prep/labels_stage.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <limits>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/bas_partitur.h"
#include "core/io/htk_label.h"
#include "core/io/label_json.h"
#include "core/io/textgrid.h"
#include "sim/simulator.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;
using prep::LabelsOptions;
using prep::PrepTake;
using prep::RunLabels;
using prep::SessionContext;
using test::TempDir;

// One fixture per actor: the simple actor's aligner has only its jitter, the realistic actor's
// makes a real aligner's mistakes (sim/aligner_errors.h).
template <sim::ActorModel kActor>
class LabelsOn : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    auto options = test::SmallSession(dir_->path() / "session", 3, {core::Emotion::kNeutral, core::Emotion::kHappy},
                                      test::Seed());
    options.actor_model = kActor;
    sim::Simulate(options);
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path Session() { return dir_->path() / "session"; }

  static std::vector<std::string> TakeIds() {
    std::vector<std::string> ids;
    for (const auto& entry : fs::directory_iterator(Session() / "takes")) ids.push_back(entry.path().filename().string());
    std::sort(ids.begin(), ids.end());
    return ids;
  }

  static SessionContext Context() {
    SessionContext context;
    context.session_dir = Session();
    context.info = core::SessionInfo::Load(Session() / "session.json");
    context.layout = core::MarkerLayout::Load(Session() / "layout.json");
    context.visemes = core::VisemeMap::Default();
    return context;
  }

  // The take as the stages before labels leave it; sync values from the truth (the sync stage is
  // tested on its own).
  static PrepTake Take(const std::string& id, bool synced = true) {
    PrepTake take;
    take.id = id;
    take.take_dir = Session() / "takes" / id;
    take.info = core::TakeInfo::Load(take.take_dir / "take.json");
    if (synced) {
      const auto sync = test::ReadJson(Session() / "truth" / id / "sync.json");
      take.audio_offset_s = sync["offset_s"].template get<double>();
      take.drift_ppm = sync["drift_ppm"].template get<double>();
      take.audio_file = sync["audio_file"].template get<std::string>();
    }
    return take;
  }

  static core::Annotation Truth(const std::string& id) {
    return io::ReadTextGrid(Session() / "truth" / id / "phones.TextGrid");
  }

  // Every take's truth tiers converted to audio time with the true offset and drift: a perfect
  // aligner's output for the session recording. `edit` may change the phone labels.
  static core::Annotation PerfectAligner(const std::function<std::string(const std::string&)>& edit = {}) {
    core::Annotation out;
    core::LabelTier words{"words", core::TierKind::kInterval, 0, 0, {}, {}};
    core::LabelTier phones{"phones", core::TierKind::kInterval, 0, 0, {}, {}};
    // In recording order: the tiers must be in time order.
    std::vector<std::pair<double, std::string>> order;
    for (const auto& id : TakeIds())
      order.emplace_back(test::ReadJson(Session() / "truth" / id / "sync.json")["offset_s"].template get<double>(), id);
    std::sort(order.begin(), order.end());
    for (const auto& [offset_s, id] : order) {
      const auto sync = test::ReadJson(Session() / "truth" / id / "sync.json");
      const double offset = offset_s, scale = 1 + 1e-6 * sync["drift_ppm"].template get<double>();
      const auto truth = Truth(id);
      for (const auto& i : truth.FindTier("words")->intervals)
        words.intervals.push_back({offset + i.start_s * scale, offset + i.end_s * scale, i.label});
      for (const auto& i : truth.FindTier("phones")->intervals)
        phones.intervals.push_back({offset + i.start_s * scale, offset + i.end_s * scale, edit ? edit(i.label) : i.label});
    }
    out.end_s = words.end_s = phones.end_s = std::max(words.intervals.back().end_s, phones.intervals.back().end_s);
    out.tiers = {words, phones};
    return out;
  }

  static bool IsPause(const std::string& label) { return label.empty() || label == "_" || label == "sil"; }

  // Largest boundary error of the mapped phones against the truth (speech phones matched in
  // order; the labels must agree).
  static double MaxBoundaryError(const core::Annotation& mapped, const core::Annotation& truth) {
    std::vector<core::Interval> a, b;
    for (const auto& i : mapped.FindTier("phones")->intervals)
      if (!IsPause(i.label)) a.push_back(i);
    for (const auto& i : truth.FindTier("phones")->intervals)
      if (!IsPause(i.label)) b.push_back(i);
    EXPECT_EQ(a.size(), b.size());
    double worst = 0;
    for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k) {
      EXPECT_EQ(a[k].label, b[k].label) << "phone " << k;
      worst = std::max({worst, std::abs(a[k].start_s - b[k].start_s), std::abs(a[k].end_s - b[k].end_s)});
    }
    return worst;
  }

  static std::string ErrorOf(const std::function<void()>& body) {
    try {
      body();
    } catch (const Error& e) {
      return e.what();
    }
    return "(no error)";
  }

  static TempDir* dir_;
};
template <sim::ActorModel kActor>
TempDir* LabelsOn<kActor>::dir_ = nullptr;
using Labels = LabelsOn<sim::ActorModel::kSimple>;
using RealisticLabels = LabelsOn<sim::ActorModel::kRealistic>;

// Boundaries between consecutive phone intervals, take edges excluded (seconds).
std::vector<double> InnerBoundaries(const core::Annotation& labels) {
  std::vector<double> out;
  const auto& intervals = labels.FindTier("phones")->intervals;
  for (std::size_t k = 1; k < intervals.size(); ++k) out.push_back(intervals[k].start_s);
  return out;
}

double Nearest(const std::vector<double>& sorted, double t) {
  const auto at = std::lower_bound(sorted.begin(), sorted.end(), t);
  double best = std::numeric_limits<double>::infinity();
  if (at != sorted.end()) best = *at - t;
  if (at != sorted.begin()) best = std::min(best, t - *(at - 1));
  return best;
}

TEST_F(Labels, SimulatorAlignerOutputWithinItsJitter) {
  const auto context = Context();
  const double tolerance = sim::SimulationOptions{}.aligner_jitter_s + 0.001;
  double worst = 0;
  for (const auto& id : TakeIds()) {
    PrepTake take = Take(id);
    const auto summary = RunLabels(take, context, {});
    EXPECT_EQ(summary.source.filename(), "session.TextGrid");
    EXPECT_EQ(summary.phone_tier, "phones");
    EXPECT_GT(summary.phones, 5);
    EXPECT_GT(summary.words, 1);
    const double error = MaxBoundaryError(take.labels, Truth(id));
    worst = std::max(worst, error);
    EXPECT_LE(error, tolerance) << id;
    // Every tier covers the take without holes, and visemes follow the phones one to one.
    const double duration = take.info.duration_s();
    for (const char* name : {"words", "phones", "visemes"}) {
      const auto* tier = take.labels.FindTier(name);
      ASSERT_NE(tier, nullptr) << name;
      EXPECT_DOUBLE_EQ(tier->intervals.front().start_s, 0.0);
      EXPECT_DOUBLE_EQ(tier->intervals.back().end_s, duration);
      for (std::size_t k = 1; k < tier->intervals.size(); ++k)
        EXPECT_DOUBLE_EQ(tier->intervals[k].start_s, tier->intervals[k - 1].end_s);
    }
    ASSERT_EQ(take.labels.FindTier("visemes")->size(), take.labels.FindTier("phones")->size());
    EXPECT_EQ(take.info.history.back().stage, core::Stage::kLabels);
    EXPECT_EQ(take.info.history.back().details["phone_set"], "espeak-sv");
  }
  std::cout << "simulator aligner: max boundary error " << worst * 1000 << " ms (jitter ±"
            << sim::SimulationOptions{}.aligner_jitter_s * 1000 << " ms)\n";
}

// The realistic actor's aligner misplaces boundaries by 30–80 ms and merges or splits phones, so
// the simple actor's bound (every boundary within the jitter) cannot hold; the bound re-derived:
// the stage must carry the aligner's output into take time within 1 ms (what it adds, as for the
// simple actor), and the share of true boundaries within 20 ms of a label boundary stays near the
// 85–95 % that evaluations of real forced aligners report (docs/simulator.md). 216 boundaries give
// a binomial σ of 2 %: 85.6 % on the default seed, 89.8–93.1 % on seeds 1–6; the floor is 80 %.
TEST_F(RealisticLabels, AlignerMistakesPassIntoTakeTimeUnchanged) {
  const auto context = Context();
  const core::Annotation aligner = io::ReadTextGrid(Session() / "labels" / "session.TextGrid");
  std::int64_t within_20ms = 0, true_boundaries = 0, off_30ms = 0;
  double worst_carry = 0;
  for (const auto& id : TakeIds()) {
    PrepTake take = Take(id);
    const auto summary = RunLabels(take, context, {});
    ASSERT_EQ(summary.source, Session() / "labels" / "session.TextGrid");
    const std::vector<double> labelled = InnerBoundaries(take.labels);
    // The aligner's boundaries inside this take, mapped to take time with the true sync.
    const double scale = 1 + 1e-6 * take.drift_ppm, duration = take.info.duration_s();
    std::vector<double> carried;
    for (double t : InnerBoundaries(aligner)) {
      const double in_take = (t - *take.audio_offset_s) / scale;
      if (in_take > 1e-3 && in_take < duration - 1e-3) carried.push_back(in_take);
    }
    ASSERT_EQ(carried.size(), labelled.size()) << id;
    for (std::size_t k = 0; k < carried.size(); ++k) worst_carry = std::max(worst_carry, std::abs(carried[k] - labelled[k]));
    for (double t : InnerBoundaries(Truth(id))) {
      const double error = Nearest(labelled, t);
      ++true_boundaries;
      within_20ms += error <= 0.020;
      off_30ms += error >= 0.030;
    }
  }
  const double share = static_cast<double>(within_20ms) / static_cast<double>(true_boundaries);
  std::printf("realistic aligner: %.1f %% of %lld true boundaries within 20 ms, %lld off by >= 30 ms; carried within %.3f ms\n",
              100 * share, static_cast<long long>(true_boundaries), static_cast<long long>(off_30ms), worst_carry * 1e3);
  EXPECT_LE(worst_carry, 0.001);
  EXPECT_GT(true_boundaries, 100);
  EXPECT_GE(share, 0.80);
  EXPECT_LE(share, 0.97);  // the mistakes are there
  EXPECT_GT(off_30ms, 0);
}

TEST_F(Labels, EveryFormatRoundTripsIntoTakeTimeWithin1ms) {
  const auto context = Context();
  const core::Annotation aligner = PerfectAligner();
  struct Case {
    const char* name;
    const char* file;
    double tolerance;
  };
  const Case cases[] = {{"textgrid-long", "session.TextGrid", 0.001}, {"textgrid-short", "session.TextGrid", 0.001},
                        {"json", "session.json", 0.001},             {"htk", "session.lab", 0.001},
                        {"bas", "session.par", 0.001 + 1.0 / 16000}};
  TempDir out;
  for (const auto& c : cases) {
    const fs::path dir = out / c.name;
    fs::create_directories(dir);
    const std::string name = c.name;
    if (name == "textgrid-long") io::WriteTextGrid(aligner, dir / c.file, io::TextGridStyle::kLong);
    if (name == "textgrid-short") io::WriteTextGrid(aligner, dir / c.file, io::TextGridStyle::kShort);
    if (name == "json") io::WriteLabelJson(aligner, dir / c.file);
    if (name == "htk") io::WriteHtkLabel(aligner, dir / c.file, "phones");
    if (name == "bas") io::WriteBasPartitur(aligner, dir / c.file, 16000.0);
    LabelsOptions options;
    options.labels_dir = dir;
    double worst = 0;
    for (const auto& id : TakeIds()) {
      PrepTake take = Take(id);
      const auto summary = RunLabels(take, context, options);
      EXPECT_EQ(summary.source, dir / c.file);
      const double error = MaxBoundaryError(take.labels, Truth(id));
      EXPECT_LE(error, c.tolerance) << c.name << " " << id;
      worst = std::max(worst, error);
    }
    std::cout << c.name << ": max boundary error " << worst * 1000 << " ms\n";
  }
}

TEST_F(Labels, PerTakeFileFoundByTakeId) {
  const auto id = TakeIds().front();
  TempDir dir;
  io::WriteTextGrid(PerfectAligner(), dir / (id + ".TextGrid"));
  LabelsOptions options;
  options.labels_dir = dir.path();
  PrepTake take = Take(id);
  take.audio_file = "audio/" + id + "-elsewhere.wav";
  const auto summary = RunLabels(take, Context(), options);
  EXPECT_EQ(summary.source.filename(), id + ".TextGrid");
  EXPECT_LE(MaxBoundaryError(take.labels, Truth(id)), 0.001);
}

// Representative phone of each viseme class in each phone set, from the map file itself, so the
// expectation does not go through VisemeMap::Lookup.
struct PhoneSetTable {
  std::map<std::string, std::string> phone_of_class;
  std::map<std::string, std::string> class_of_phone;
};
PhoneSetTable TableOf(const std::string& set) {
  const auto json = test::ReadJson(test::SourceDir() / "data" / "visemes" / "swedish25.json");
  PhoneSetTable table;
  for (const auto& entry : json["phone_sets"][set]["map"]) {
    const std::string cls = entry["class"];
    const std::string phone = entry["phones"].back();  // the last: often not ASCII in IPA
    table.phone_of_class.emplace(cls, phone);
    for (const auto& p : entry["phones"]) table.class_of_phone.emplace(p.get<std::string>(), cls);
  }
  return table;
}

TEST_F(Labels, VisemesForEveryPhoneSet) {
  const auto context = Context();
  const auto& map = *context.visemes;
  for (core::PhoneSet set : {core::PhoneSet::kSampaSwedish, core::PhoneSet::kIpa, core::PhoneSet::kArpabet}) {
    const PhoneSetTable table = TableOf(core::ToString(set));
    // Each espeak phone of the truth becomes the target set's phone of the same class (a class
    // the set lacks, as ARPAbet lacks the Swedish rounded front vowels, falls back to "A").
    auto translate = [&](const std::string& phone) {
      if (phone.empty() || phone == "_") return phone == "_" ? std::string("sil") : phone;
      const auto cls = map.Lookup(core::PhoneSet::kEspeakSwedish, phone);
      EXPECT_TRUE(cls) << phone;
      const auto it = table.phone_of_class.find(map.class_name(cls.value_or(0)));
      return it != table.phone_of_class.end() ? it->second : table.phone_of_class.at("A");
    };
    TempDir dir;
    io::WriteTextGrid(PerfectAligner(translate), dir / "session.TextGrid");
    LabelsOptions options;
    options.labels_dir = dir.path();
    options.phone_set = set;
    int checked = 0;
    for (const auto& id : TakeIds()) {
      PrepTake take = Take(id);
      RunLabels(take, context, options);
      const auto& phones = take.labels.FindTier("phones")->intervals;
      const auto& visemes = take.labels.FindTier("visemes")->intervals;
      ASSERT_EQ(phones.size(), visemes.size());
      for (std::size_t k = 0; k < phones.size(); ++k) {
        const auto it = table.class_of_phone.find(phones[k].label);
        const std::string expected = it != table.class_of_phone.end() ? it->second : "sil";
        EXPECT_EQ(visemes[k].label, expected) << core::ToString(set) << " " << phones[k].label;
        ++checked;
      }
    }
    EXPECT_GT(checked, 30);
    // The IPA file's non-ASCII phones give it away when detection is on.
    if (set == core::PhoneSet::kIpa) {
      LabelsOptions detect = options;
      detect.phone_set = core::PhoneSet::kEspeakSwedish;
      PrepTake take = Take(TakeIds().front());
      EXPECT_NE(ErrorOf([&] { RunLabels(take, context, detect); }), "(no error)");
      detect.detect_phone_set = true;
      const auto summary = RunLabels(take, context, detect);
      EXPECT_TRUE(summary.fallback_phones.empty());
      EXPECT_EQ(summary.warnings.size(), 1u);
    }
  }
}

TEST_F(Labels, UnknownPhonesAreListedOrMappedToTheFallback) {
  const auto context = Context();
  int replaced = 0;
  TempDir dir;
  io::WriteTextGrid(PerfectAligner([&](const std::string& phone) {
                      if (phone.empty() || phone == "_") return phone;
                      return ++replaced % 7 == 0 ? std::string(replaced % 2 ? "QQQ" : "XYZ") : phone;
                    }),
                    dir / "session.TextGrid");
  LabelsOptions options;
  options.labels_dir = dir.path();
  const auto id = TakeIds().front();
  PrepTake take = Take(id);
  const std::string error = ErrorOf([&] { RunLabels(take, context, options); });
  EXPECT_NE(error.find("take " + id + ", labels:"), std::string::npos) << error;
  EXPECT_NE(error.find("QQQ"), std::string::npos) << error;
  EXPECT_NE(error.find("XYZ"), std::string::npos) << error;
  EXPECT_NE(error.find("espeak-sv"), std::string::npos) << error;

  options.fallback_class = "SCHWA";
  const auto summary = RunLabels(take, context, options);
  EXPECT_EQ(summary.warnings.size(), 1u);
  ASSERT_FALSE(summary.fallback_phones.empty());
  const auto& phones = take.labels.FindTier("phones")->intervals;
  const auto& visemes = take.labels.FindTier("visemes")->intervals;
  int fallbacks = 0;
  for (std::size_t k = 0; k < phones.size(); ++k)
    if (phones[k].label == "QQQ" || phones[k].label == "XYZ") {
      EXPECT_EQ(visemes[k].label, "SCHWA");
      ++fallbacks;
    }
  EXPECT_GT(fallbacks, 0);
  options.fallback_class = "NOPE";
  EXPECT_NE(ErrorOf([&] { RunLabels(take, context, options); }).find("SCHWA"), std::string::npos);
}

TEST_F(Labels, LabelsThatDoNotCoverTheTakeAreRejected) {
  const auto context = Context();
  const auto id = TakeIds().front();
  // A wrong sync offset puts the take where no labels are.
  PrepTake take = Take(id);
  *take.audio_offset_s += 1000.0;
  std::string error = ErrorOf([&] { RunLabels(take, context, {}); });
  EXPECT_NE(error.find("no labels inside the take"), std::string::npos) << error;
  EXPECT_NE(error.find(id), std::string::npos) << error;

  // Labels for only the first 30 % of the take.
  PrepTake partial = Take(id);
  const double duration = partial.info.duration_s();
  const double scale = 1 + 1e-6 * partial.drift_ppm;
  core::Annotation labels;
  core::LabelTier phones{"phones", core::TierKind::kInterval, 0, 0, {}, {}};
  const double t0 = *partial.audio_offset_s;
  for (int k = 0; k < 6; ++k)
    phones.intervals.push_back({t0 + 0.05 * k * duration * scale, t0 + 0.05 * (k + 1) * duration * scale, "a"});
  labels.tiers = {phones};
  TempDir dir;
  io::WriteTextGrid(labels, dir / "session.TextGrid");
  LabelsOptions options;
  options.labels_dir = dir.path();
  error = ErrorOf([&] { RunLabels(partial, context, options); });
  EXPECT_NE(error.find("cover only 30 %"), std::string::npos) << error;
  options.min_coverage = 0.2;
  EXPECT_NO_THROW(RunLabels(partial, context, options));
}

TEST_F(Labels, SpeakerPrefixedTiersAndMissingTiers) {
  const auto context = Context();
  core::Annotation aligner = PerfectAligner();
  aligner.tiers[0].name = "spk01 - words";
  aligner.tiers[1].name = "spk01 - phones";
  TempDir dir;
  io::WriteTextGrid(aligner, dir / "session.TextGrid");
  LabelsOptions options;
  options.labels_dir = dir.path();
  const auto id = TakeIds().front();
  PrepTake take = Take(id);
  const auto summary = RunLabels(take, context, options);
  EXPECT_EQ(summary.phone_tier, "spk01 - phones");
  EXPECT_GT(summary.words, 1);
  EXPECT_LE(MaxBoundaryError(take.labels, Truth(id)), 0.001);

  aligner.tiers[0].name = "orthography";
  aligner.tiers[1].name = "segments";
  io::WriteTextGrid(aligner, dir / "session.TextGrid");
  const std::string error = ErrorOf([&] { RunLabels(take, context, options); });
  EXPECT_NE(error.find("no interval tier named phones"), std::string::npos) << error;
  EXPECT_NE(error.find("\"segments\""), std::string::npos) << error;
  EXPECT_NE(error.find("\"orthography\""), std::string::npos) << error;
  options.phone_tier_names = {"phones", "segments"};
  EXPECT_EQ(RunLabels(take, context, options).phone_tier, "segments");
}

TEST_F(Labels, MissingFilesAndSyncAreExplained) {
  const auto context = Context();
  const auto id = TakeIds().front();
  TempDir empty;
  LabelsOptions options;
  options.labels_dir = empty.path();
  PrepTake take = Take(id);
  std::string error = ErrorOf([&] { RunLabels(take, context, options); });
  EXPECT_NE(error.find("no aligner output for audio/session.wav"), std::string::npos) << error;
  for (const std::string& name : std::vector<std::string>{"session.TextGrid", "session.json", "session.lab", "session.par", id + ".TextGrid"})
    EXPECT_NE(error.find(name), std::string::npos) << name << ": " << error;

  // Without sync the aligner's audio time cannot be used …
  PrepTake unsynced = Take(id, /*synced=*/false);
  error = ErrorOf([&] { RunLabels(unsynced, context, {}); });
  EXPECT_NE(error.find("sync stage has not run"), std::string::npos) << error;
  // … but the session's own transcription can, and it is already in take time.
  LabelsOptions truth;
  truth.use_truth_transcription = true;
  const auto summary = RunLabels(unsynced, context, truth);
  EXPECT_TRUE(summary.from_truth);
  EXPECT_DOUBLE_EQ(MaxBoundaryError(unsynced.labels, Truth(id)), 0.0);
  EXPECT_EQ(unsynced.info.history.back().details["from_truth"], true);
  // With no aligner output at all it stands in as well.
  truth.labels_dir = empty.path();
  EXPECT_TRUE(RunLabels(take, context, truth).from_truth);
}

TEST(LabelsOptionsCheck, NamesTheField) {
  LabelsOptions options;
  EXPECT_NO_THROW(options.Check());
  options.phone_tier_names.clear();
  EXPECT_THROW(options.Check(), OptionsError);
  options = {};
  options.min_coverage = 2;
  try {
    options.Check();
    FAIL();
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("min_coverage = 2"), std::string::npos) << e.what();
  }
  options = {};
  options.fallback_class = "";
  EXPECT_THROW(options.Check(), OptionsError);
}

}  // namespace
}  // namespace facecap
