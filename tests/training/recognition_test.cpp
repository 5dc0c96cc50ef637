// The recognisability stand-in (training/recognition.h, emotion_features.h):
// - grouped folds never put a sentence on both sides, and every sample is tested once;
// - Wilson intervals against published values;
// - the feature blocks on hand-made trajectories (tempo and coupling do not change when the
//   motion is scaled, as an emotion's intensity scales it);
// - on a small realistic-actor session: the recorded confusion matrix is not diagonal, accuracy
//   is above chance with its whole interval, the paper's four-category check uses exactly those
//   four, the synthesised tables count every model's synthesis of the held-out sentences, and the
//   evaluation JSON and the report carry both tables of both checks.
// - With FACECAP_RECOG_CORPUS=<corpus.h5>: the leave-one-sentence-out accuracy of each candidate
//   feature set on that corpus, printed (the measurement behind FeatureSet::Default, docs/model.md);
//   with FACECAP_RECOG_MODELS=<models folder> as well, the synthesised accuracy of each set.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "core/error.h"
#include "prep/corpus_reader.h"
#include "prep/pipeline.h"
#include "sim/simulator.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"
#include "training/emotion_classifier.h"
#include "training/evaluation.h"
#include "training/model.h"
#include "training/recognition.h"
#include "training/report.h"
#include "training/trainer.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using train::FeatureBlock;
using train::FeatureSet;

TEST(GroupFolds, NoSentenceIsOnBothSidesAndEverySampleIsTestedOnce) {
  auto rng = Rng(7);
  std::vector<std::string> groups;
  for (int i = 0; i < 200; ++i) groups.push_back("s" + std::to_string(rng() % 13));
  const auto folds = train::LeaveOneGroupOutFolds(groups);
  ASSERT_EQ(folds.size(), std::set<std::string>(groups.begin(), groups.end()).size());
  std::vector<int> tested(groups.size(), 0);
  for (const auto& fold : folds) {
    std::set<std::string> train_groups, test_groups;
    for (std::size_t i : fold.train) train_groups.insert(groups[i]);
    for (std::size_t i : fold.test) test_groups.insert(groups[i]), ++tested[i];
    EXPECT_EQ(test_groups, std::set<std::string>{fold.held_out});
    EXPECT_EQ(train_groups.count(fold.held_out), 0u);
    EXPECT_EQ(fold.train.size() + fold.test.size(), groups.size());
  }
  for (int count : tested) EXPECT_EQ(count, 1);
  EXPECT_THROW(train::LeaveOneGroupOutFolds({"a", "a"}), Error);
}

TEST(RecognitionStatistics, WilsonIntervalsMatchPublishedValues) {
  // 73 of 100 (the paper's happy rate as a count): 63.6–80.7 %; exact to the formula's digits.
  const auto happy = train::WilsonInterval(73, 100);
  EXPECT_NEAR(happy.low, 0.63567883232055, 1e-12);
  EXPECT_NEAR(happy.high, 0.8073041585042364, 1e-12);
  const auto six = train::WilsonInterval(6, 10);
  EXPECT_NEAR(six.low, 0.31267376973365824, 1e-12);
  EXPECT_NEAR(six.high, 0.8318196702937638, 1e-12);
  const auto one = train::WilsonInterval(1, 7);
  EXPECT_NEAR(one.low, 0.02567962434474355, 1e-12);
  EXPECT_NEAR(one.high, 0.5131278292743189, 1e-12);
}

// Two FAP columns (ids 3 and 31: jaw and inner brow) moving as sines of 2 and 5 Hz, the brow
// following the jaw with gain `brow_gain`, all scaled by `scale`.
Eigen::MatrixXd Sines(double scale, double brow_gain) {
  const double fps = 60.0;
  Eigen::MatrixXd faps(240, 2);
  for (Eigen::Index t = 0; t < faps.rows(); ++t) {
    const double s = static_cast<double>(t) / fps;
    const double jaw = 10 * std::sin(2 * M_PI * 2 * s) + 3 * std::sin(2 * M_PI * 5 * s);
    faps(t, 0) = scale * jaw;
    faps(t, 1) = scale * (brow_gain * jaw + std::cos(2 * M_PI * 0.5 * s));
  }
  return faps;
}

TEST(EmotionFeatures, TempoAndCouplingDoNotScaleWithIntensity) {
  const std::vector<int> ids = {3, 31};
  const FeatureSet set = FeatureSet::Parse("mean+tempo+coupling");
  ASSERT_EQ(set.Name(), "mean+tempo+coupling");
  const Eigen::VectorXd weak = train::EmotionFeatures(Sines(0.3, 0.5), 60.0, ids, set);
  const Eigen::VectorXd strong = train::EmotionFeatures(Sines(1.0, 0.5), 60.0, ids, set);
  ASSERT_EQ(weak.size(), 2 + 4 + 1);  // means, tempo (2 per FAP), one region pair
  // Tempo and coupling are scale-free; the means are not (they are ~0 here, so compare spreads).
  for (Eigen::Index k = 2; k < weak.size(); ++k) EXPECT_NEAR(weak[k], strong[k], 1e-9) << k;
  // The jaw's mean crossings: a 2 Hz wave with a 5 Hz ripple crosses its mean ≈ 4 times per second or more.
  EXPECT_GT(strong[4], 3.5);
  EXPECT_LT(strong[4], 12.0);
  // Coupling is the correlation of jaw and brow: a brow that follows the jaw correlates positively.
  EXPECT_GT(strong[6], 0.5);
  const Eigen::VectorXd opposed = train::EmotionFeatures(Sines(1.0, -0.5), 60.0, ids, set);
  EXPECT_LT(opposed[6], -0.5);
  // The legacy set is what it was: 3·D values, mean first.
  EXPECT_EQ(train::EmotionFeatures(Sines(1.0, 0.5), 60.0).size(), 6);
}

TEST(EmotionFeatures, BadSetsAndIdsGetClearErrors) {
  try {
    FeatureSet::Parse("mean+wobble");
    ADD_FAILURE() << "parsed an unknown block";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("\"wobble\""), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("coupling"), std::string::npos) << e.what();  // lists the known ones
  }
  EXPECT_THROW(FeatureSet::Parse("mean+mean"), Error);
  EXPECT_THROW(FeatureSet::Parse(""), Error);
  try {
    train::EmotionFeatures(Sines(1.0, 0.5), 60.0, {3}, FeatureSet::Parse("coupling"));
    ADD_FAILURE() << "coupling without an id per column";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("FAP id of each of the 2 columns"), std::string::npos) << e.what();
  }
  EXPECT_THROW(train::EmotionFeatures(Sines(1.0, 0.5), 60.0, {3, 4}, FeatureSet::Parse("coupling")), Error);  // 1 region
}

// A small realistic-actor session in all seven emotions, prepped and trained quickly, once.
class RealisticRecognition : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    const fs::path session = dir_->path() / "session";
    auto options = SmallSession(session, 8, std::vector<core::Emotion>(core::kAllEmotions.begin(), core::kAllEmotions.end()), Seed());
    options.actor_model = sim::ActorModel::kRealistic;
    sim::Simulate(options);
    prep::PrepOptions prep;
    prep.export_split.test_sentences_per_emotion = 2;
    prep::RunPrep(session, prep);
    corpus_ = new prep::Corpus(prep::ReadCorpus(session / "corpus.h5"));
    train::TrainOptions train;
    train.pca.components = 4;
    train.fit.max_iterations = 6;
    models_ = new std::vector<train::Model>(train::TrainModels(*corpus_, train));
  }
  static void TearDownTestSuite() {
    delete models_;
    delete corpus_;
    delete dir_;
  }
  static TempDir* dir_;
  static prep::Corpus* corpus_;
  static std::vector<train::Model>* models_;
};
TempDir* RealisticRecognition::dir_ = nullptr;
prep::Corpus* RealisticRecognition::corpus_ = nullptr;
std::vector<train::Model>* RealisticRecognition::models_ = nullptr;

std::int64_t OffDiagonal(const train::RecognitionTable& t) {
  std::int64_t off = 0;
  for (std::size_t r = 0; r < t.emotions.size(); ++r)
    for (std::size_t c = 0; c < t.categories.size(); ++c)
      if (t.emotions[r] != t.categories[c]) off += t.counts[r][c];
  return off;
}

TEST_F(RealisticRecognition, RecordedConfusionsAreNonTrivialAndAccuracyIsAboveChance) {
  const train::RecognitionResult r = train::RecogniseEmotions(*corpus_, *models_);
  ASSERT_EQ(r.features, FeatureSet::Default().Name());
  ASSERT_EQ(r.timing, "neutral");
  const train::RecognitionCheck* all = r.Find("all");
  ASSERT_NE(all, nullptr);
  ASSERT_EQ(all->emotions.size(), 7u);
  const auto& recorded = all->recorded;
  std::printf("%s", train::FormatTable(recorded, "recorded, all (leave-one-sentence-out)").c_str());
  EXPECT_EQ(recorded.overall.trials, 7 * 8);  // every recorded utterance, each tested once
  EXPECT_EQ(all->recorded_sentences, 8);
  EXPECT_GT(OffDiagonal(recorded), 0) << "a diagonal matrix: the emotions are separable by construction";
  EXPECT_LT(recorded.overall.rate, 1.0);
  EXPECT_GT(recorded.overall.ci95.low, recorded.chance) << "accuracy " << recorded.overall.rate;
  EXPECT_LT(recorded.overall.p_chance, 1e-6);
  // The synthesised side: 7 models × the 2 neutral test sentences, classified by a classifier that
  // never saw those 2 sentences (6 sentences × 7 emotions to learn from).
  EXPECT_EQ(all->synthesised.overall.trials, 7 * 2);
  EXPECT_EQ(all->synthesised_sentences, 2);
  EXPECT_EQ(all->classifier_utterances, 7 * 6);
  for (const auto& row : all->synthesised.rows) EXPECT_EQ(row.trials, 2) << row.emotion;
}

TEST_F(RealisticRecognition, TheFourCategoryCheckUsesExactlyTheFour) {
  const train::RecognitionResult r = train::RecogniseEmotions(*corpus_, *models_);
  const train::RecognitionCheck* four = r.Find("paper4");
  ASSERT_NE(four, nullptr);
  const std::vector<std::string> expected = {"angry", "happy", "neutral", "sad"};
  EXPECT_EQ(four->emotions, expected);
  EXPECT_EQ(four->recorded.categories, expected);
  EXPECT_EQ(four->recorded.emotions, expected);
  EXPECT_EQ(four->synthesised.categories, expected);
  EXPECT_DOUBLE_EQ(four->recorded.chance, 0.25);
  EXPECT_EQ(four->recorded.overall.trials, 4 * 8);
  EXPECT_EQ(four->synthesised.overall.trials, 4 * 2);
  EXPECT_EQ(four->classifier_utterances, 4 * 6);
  EXPECT_NE(four->classifier.find("4 classes"), std::string::npos) << four->classifier;
  // Trained on the four only, it is a different classifier from the seven-way one.
  EXPECT_NE(r.Find("all")->classifier.find("7 classes"), std::string::npos);
}

TEST_F(RealisticRecognition, JsonAndReportCarryBothTablesOfBothChecks) {
  train::EvalOptions options;
  options.allow_unseen_visemes = true;
  const train::Evaluation evaluation = train::Evaluate(*corpus_, *models_, options);
  ASSERT_TRUE(evaluation.recognition.has_value());
  const auto json = evaluation.ToJson();
  const auto& checks = json.at("recognition").at("checks");
  ASSERT_EQ(checks.size(), 2u);
  EXPECT_EQ(checks[0].at("name"), "all");
  EXPECT_EQ(checks[1].at("name"), "paper4");
  for (const auto& check : checks) {
    for (const char* side : {"recorded", "synthesised"}) {
      const auto& table = check.at(side);
      EXPECT_EQ(table.at("confusion").size(), check.at("emotions").size()) << side;
      EXPECT_TRUE(table.at("overall").contains("ci95_low")) << side;
      EXPECT_EQ(table.at("per_emotion").size(), check.at("emotions").size()) << side;
    }
  }
  EXPECT_EQ(checks[1].at("recorded").at("chance"), 0.25);

  const fs::path report = dir_->path() / "report";
  train::WriteReport(evaluation, *models_, report);
  std::ifstream in(report / "report.html");
  std::stringstream html;
  html << in.rdbuf();
  const std::string text = html.str();
  EXPECT_NE(text.find("<h3>All 7 emotions</h3>"), std::string::npos);
  EXPECT_NE(text.find("<h3>The paper's four categories</h3>"), std::string::npos);
  std::size_t recorded = 0, synthesised = 0;
  for (std::size_t at = 0; (at = text.find("recorded as \xE2\x86\x93", at)) != std::string::npos; ++at) ++recorded;
  for (std::size_t at = 0; (at = text.find("synthesised as \xE2\x86\x93", at)) != std::string::npos; ++at) ++synthesised;
  EXPECT_EQ(recorded, 2u);
  EXPECT_EQ(synthesised, 2u);
  EXPECT_NE(text.find("95 % CI (Wilson, %)"), std::string::npos);
  EXPECT_NE(text.find("What the classifier stands in for"), std::string::npos);
  EXPECT_TRUE(fs::exists(report / "recognition_recorded.png"));
  EXPECT_TRUE(fs::exists(report / "recognition_confusion.png"));
}

// The measurement behind FeatureSet::Default (docs/model.md): leave-one-sentence-out accuracy
// of candidate sets on a corpus of the realistic actor, all emotions and the paper's four.
TEST(RecognitionFeatures, CandidateSetsOnACorpus) {
  const char* path = std::getenv("FACECAP_RECOG_CORPUS");
  if (!path) GTEST_SKIP() << "set FACECAP_RECOG_CORPUS=<corpus.h5> to measure the feature sets on it";
  prep::CorpusReadOptions read;
  read.markers = false;
  const prep::Corpus corpus = prep::ReadCorpus(path, read);
  std::vector<train::Model> models;  // FACECAP_RECOG_MODELS=<facecap train --out>: also the syntheses
  if (const char* dir = std::getenv("FACECAP_RECOG_MODELS"))
    for (const auto& entry : fs::directory_iterator(dir))
      if (entry.path().extension() == ".json") models.push_back(train::LoadModel(entry.path()));
  std::vector<const prep::CorpusUtterance*> utterances;
  std::set<std::string> emotion_set;
  for (const auto& u : corpus.utterances) utterances.push_back(&u), emotion_set.insert(u.emotion);
  const std::vector<std::string> all(emotion_set.begin(), emotion_set.end());
  for (const char* name : {"mean", "spread", "speed", "peak-speed", "range", "tempo", "coupling", "mean+spread+speed",
                           "spread+speed+tempo+coupling", "tempo+coupling", "mean+spread+speed+tempo",
                           "mean+spread+speed+coupling", "mean+spread+speed+tempo+coupling",
                           "mean+spread+speed+peak-speed+range+tempo+coupling", "mean+coupling", "spread+coupling",
                           "range+coupling", "speed+coupling", "mean+tempo+coupling", "tempo+coupling+range"}) {
    const FeatureSet set = FeatureSet::Parse(name);
    std::vector<Eigen::VectorXd> features;
    for (const auto* u : utterances) features.push_back(train::EmotionFeatures(u->faps, corpus.fps, corpus.fap_ids, set));
    const auto seven = train::RecordedRecognition(utterances, features, all);
    const auto four = train::RecordedRecognition(utterances, features, train::PaperFourEmotions());
    std::printf("%-52s %4lld features  all %5.1f %% [%4.1f, %4.1f]  four %5.1f %% [%4.1f, %4.1f]\n", name,
                static_cast<long long>(features.front().size()), 100 * seven.overall.rate, 100 * seven.overall.ci95.low,
                100 * seven.overall.ci95.high, 100 * four.overall.rate, 100 * four.overall.ci95.low,
                100 * four.overall.ci95.high);
    EXPECT_GT(seven.overall.trials, 0);
    if (!models.empty()) {  // the synthesised side too, with these features
      train::RecognitionOptions options;
      options.features = set;
      const auto r = train::RecogniseEmotions(corpus, models, options);
      const auto& syn_all = r.Find("all")->synthesised.overall;
      const auto& syn_four = r.Find("paper4")->synthesised.overall;
      std::printf("%-52s synthesised     all %5.1f %% [%4.1f, %4.1f]  four %5.1f %% [%4.1f, %4.1f]\n", "", 100 * syn_all.rate,
                  100 * syn_all.ci95.low, 100 * syn_all.ci95.high, 100 * syn_four.rate, 100 * syn_four.ci95.low,
                  100 * syn_four.ci95.high);
    }
  }
}

}  // namespace
}  // namespace facecap::test
