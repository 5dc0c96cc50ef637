// Training end to end on simulated sessions: simulate → prep → corpus.h5 → train → evaluate.
// - Exact recovery: the cohen-massaro generator is inside the model class, so held-out error
//   must sit at the noise floor and the predictions must match the noise-free truth.
// - Model mismatch: on the default (second-order) actor the model still beats the baselines
//   by at least 30 % and each emotion's model beats the neutral one on that emotion.
// - Early stopping, reproducibility across thread counts, and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>

#include "core/error.h"
#include "prep/corpus_reader.h"
#include "prep/pipeline.h"
#include "sim/simulator.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"
#include "training/evaluation.h"
#include "training/model.h"
#include "training/synthesis.h"
#include "training/trainer.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;

// Simulates and preps a session once per (articulation, emotions, sentences) for the binary.
fs::path PreparedSession(const fs::path& dir, sim::ArticulationModel articulation, std::vector<core::Emotion> emotions,
                         int sentences, int test_sentences) {
  auto options = SmallSession(dir, sentences, std::move(emotions), Seed());
  options.articulation = articulation;
  sim::Simulate(options);
  prep::PrepOptions prep;
  prep.export_split.test_sentences_per_emotion = test_sentences;
  prep::RunPrep(dir, prep);
  return dir / "corpus.h5";
}

// RMSE of the measured FAPs against the simulator's noise-free ones (truth/<take>/faps.csv)
// over the usable frames of the emotion's test utterances: what no model can beat.
double NoiseFloor(const fs::path& session, const prep::Corpus& corpus, const std::string& emotion,
                  const train::Model* model, double* truth_rmse) {
  double measured_sum = 0, model_sum = 0;
  std::int64_t count = 0;
  for (const auto* u : corpus.Select(emotion, "test")) {
    const Csv truth = ReadCsv(session / "truth" / u->id / "faps.csv");
    EXPECT_EQ(truth.values.rows(), u->frames());
    std::int64_t filled = 0, invalid = 0;
    const auto rows = train::UsableRows(*u, corpus.marker_names.size(), filled, invalid);
    Eigen::MatrixXd predicted;
    if (model) {
      const auto plan = train::UtterancePlan::Make(model->Prepare(train::SegmentsOf(*u)), rows, corpus.fps);
      predicted = model->pca.Reconstruct(train::PredictScores(*model, plan));
    }
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const Eigen::RowVectorXd t = truth.values.row(rows[r]).tail(38);
      measured_sum += (u->faps.row(rows[r]) - t).squaredNorm();
      if (model) model_sum += (predicted.row(static_cast<Eigen::Index>(r)) - t).squaredNorm();
      count += 38;
    }
  }
  if (truth_rmse) *truth_rmse = std::sqrt(model_sum / static_cast<double>(count));
  return std::sqrt(measured_sum / static_cast<double>(count));
}

class ExactRecovery : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    corpus_path_ = PreparedSession(dir_->path() / "cm", sim::ArticulationModel::kCohenMassaro, {core::Emotion::kNeutral}, 40, 8);
  }
  static void TearDownTestSuite() { delete dir_; }
  static TempDir* dir_;
  static fs::path corpus_path_;
};
TempDir* ExactRecovery::dir_ = nullptr;
fs::path ExactRecovery::corpus_path_;

TEST_F(ExactRecovery, HeldOutErrorReachesTheNoiseFloorAndPredictionsMatchTheTruth) {
  const prep::Corpus corpus = prep::ReadCorpus(corpus_path_);
  train::TrainOptions options;
  const auto models = train::TrainModels(corpus, options);
  ASSERT_EQ(models.size(), 1u);
  const train::Model& model = models.front();
  EXPECT_GT(model.pca.KeptVarianceRatio(), 0.97);
  double truth_rmse = 0;
  const double floor = NoiseFloor(dir_->path() / "cm", corpus, "neutral", &model, &truth_rmse);
  const train::Evaluation evaluation = train::Evaluate(corpus, models, {false, false});
  const auto& e = evaluation.emotions.front();
  const double heldout = e.Find("cohen-massaro")->rmse_fapu;
  std::printf("noise floor %.3f FAPU, held-out %.3f FAPU (%.3f×), against truth %.3f FAPU\n", floor, heldout,
              heldout / floor, truth_rmse);
  EXPECT_LT(heldout, 1.10 * floor);
  EXPECT_GT(heldout, 0.95 * floor);  // below the floor would mean the test leaks the truth
  // Prediction errors against the noise-free face: measured² ≈ floor² + truth², so ≤ 0.46·floor
  // is what "within 10 %" leaves.
  EXPECT_LT(truth_rmse, 0.46 * floor);
  for (const auto& c : model.components) {
    // Early stopping: the kept parameters are the held-out minimum of the reported curve.
    double best = c.curve.front().heldout_rmse;
    int at = c.curve.front().iteration;
    for (const auto& r : c.curve)
      if (r.heldout_rmse < best) best = r.heldout_rmse, at = r.iteration;
    EXPECT_EQ(c.best_iteration, at);
  }
}

TEST_F(ExactRecovery, ModelsDoNotDependOnTheThreadCount) {
  const prep::Corpus corpus = prep::ReadCorpus(corpus_path_);
  train::TrainOptions options;
  options.pca.components = 4;
  options.fit.max_iterations = 8;
  options.threads = 1;
  auto one = train::TrainModels(corpus, options);
  options.threads = 3;
  auto three = train::TrainModels(corpus, options);
  for (auto* models : {&one, &three})
    for (auto& m : *models) {
      m.training.seconds = 0;
      for (auto& c : m.components) c.seconds = 0;
    }
  EXPECT_EQ(train::ModelToJson(one.front()), train::ModelToJson(three.front()));
}

TEST_F(ExactRecovery, BadInputGetsClearErrors) {
  const prep::Corpus corpus = prep::ReadCorpus(corpus_path_);
  train::TrainOptions options;
  options.emotions = {"happy"};
  try {
    train::TrainModels(corpus, options);
    ADD_FAILURE() << "trained an emotion the corpus lacks";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no utterances of emotion \"happy\""), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("neutral"), std::string::npos) << e.what();  // what it has
  }
  // Too few sentences to split: keep one training sentence.
  prep::Corpus tiny = corpus;
  std::erase_if(tiny.utterances, [](const auto& u) { return u.split == "train" && u.sentence_id != "s001" && u.sentence_id != "s040"; });
  std::erase_if(tiny.utterances, [&](const auto& u) { return u.split == "train" && u.sentence_id == tiny.utterances.back().sentence_id; });
  std::set<std::string> train_sentences;
  for (const auto& u : tiny.utterances)
    if (u.split == "train") train_sentences.insert(u.sentence_id);
  ASSERT_LE(train_sentences.size(), 1u);
  EXPECT_THROW(train::TrainModels(tiny, {}), Error);

  // A test viseme never seen in training: evaluation refuses unless the fallback is allowed.
  // Relabel one of the first test sentence's classes everywhere in the training sentences.
  prep::Corpus odd = corpus;
  const auto first_test = std::find_if(odd.utterances.begin(), odd.utterances.end(), [](const auto& u) { return u.split == "test"; });
  ASSERT_NE(first_test, odd.utterances.end());
  const auto speech = std::find_if(first_test->viseme_class.begin(), first_test->viseme_class.end(), [](int v) { return v != 0; });
  ASSERT_NE(speech, first_test->viseme_class.end());
  const int hidden = *speech;
  const int replacement = hidden == 1 ? 2 : 1;
  for (auto& u : odd.utterances)
    if (u.split == "train")
      for (std::size_t i = 0; i < u.viseme_class.size(); ++i)
        if (u.viseme_class[i] == hidden) {
          u.viseme_class[i] = replacement;
          u.visemes[i].label = corpus.viseme_classes[static_cast<std::size_t>(replacement)];
        }
  train::TrainOptions quick;
  quick.pca.components = 2;
  quick.fit.max_iterations = 3;
  const auto models = train::TrainModels(odd, quick);
  EXPECT_FALSE(models.front().ClassFitted(hidden));
  try {
    train::Evaluate(odd, models, {false, false});
    ADD_FAILURE() << "evaluated an unseen viseme without --allow-unseen";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("never saw in training"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(corpus.viseme_classes[static_cast<std::size_t>(hidden)]), std::string::npos) << e.what();
  }
  const auto allowed = train::Evaluate(odd, models, {true, false});
  EXPECT_TRUE(std::isfinite(allowed.emotions.front().methods.front().rmse_fapu));
  const auto synthesis = train::Synthesize(models.front(), train::SegmentsOf(*first_test), first_test->frames());
  EXPECT_TRUE(synthesis.faps.allFinite());
  EXPECT_EQ(synthesis.unseen, std::vector<std::string>{corpus.viseme_classes[static_cast<std::size_t>(hidden)]});
}

TEST(ModelMismatch, CohenMassaroBeatsTheBaselinesAndEachEmotionItsNeutralModel) {
  TempDir dir;
  const fs::path corpus_path = PreparedSession(dir / "so", sim::ArticulationModel::kSecondOrder,
                                               {core::Emotion::kNeutral, core::Emotion::kHappy}, 40, 10);
  const prep::Corpus corpus = prep::ReadCorpus(corpus_path);
  const auto models = train::TrainModels(corpus, {});
  const train::Evaluation evaluation = train::Evaluate(corpus, models, {false, true});
  for (const auto& e : evaluation.emotions) {
    const double model = e.Find("cohen-massaro")->rmse_fapu;
    const double constant = e.Find("piecewise-constant")->rmse_fapu;
    const double linear = e.Find("linear")->rmse_fapu;
    std::printf("%s: cohen-massaro %.3f, piecewise-constant %.3f (%.0f %% better), linear %.3f (%.0f %% better)\n",
                e.emotion.c_str(), model, constant, 100 * (1 - model / constant), linear, 100 * (1 - model / linear));
    EXPECT_LT(model, 0.7 * constant) << e.emotion;
    EXPECT_LT(model, 0.7 * linear) << e.emotion;
    EXPECT_LT(e.Find("cohen-massaro")->lip_rmse_mm, e.Find("piecewise-constant")->lip_rmse_mm) << e.emotion;
    if (e.emotion != "neutral") {
      ASSERT_NE(e.Find("neutral-model"), nullptr);
      EXPECT_LT(model, e.Find("neutral-model")->rmse_fapu) << e.emotion;
    }
  }
  ASSERT_TRUE(evaluation.recognition.has_value());
  const auto& all = evaluation.recognition->checks.front();
  EXPECT_GE(all.recorded.overall.rate, 0.9);  // the simple actor's held postures
  EXPECT_EQ(all.synthesised.overall.trials, 20);  // 10 neutral-timed sentences × 2 models
  EXPECT_EQ(evaluation.recognition->Find("paper4"), nullptr);  // two of the four emotions only
}

// The figures of docs/model.md ("Measured on the realistic actor"): with
// FACECAP_REALISTIC_SESSION=<prepped session> and FACECAP_REALISTIC_MODELS=<facecap train --out>,
// per emotion the noise floor (measured against truth FAPs on the test frames), the held-out
// RMSE and their ratio, and the model's error against the noise-free truth.
TEST(RealisticActorFigures, HeldOutErrorAgainstTheNoiseFloor) {
  const char* session = std::getenv("FACECAP_REALISTIC_SESSION");
  const char* models_dir = std::getenv("FACECAP_REALISTIC_MODELS");
  if (!session || !models_dir) GTEST_SKIP() << "set FACECAP_REALISTIC_SESSION and FACECAP_REALISTIC_MODELS to measure";
  const prep::Corpus corpus = prep::ReadCorpus(fs::path(session) / "corpus.h5");
  std::vector<train::Model> models;
  for (const auto& entry : fs::directory_iterator(models_dir))
    if (entry.path().extension() == ".json") models.push_back(train::LoadModel(entry.path()));
  std::sort(models.begin(), models.end(), [](const auto& a, const auto& b) { return a.emotion < b.emotion; });
  ASSERT_FALSE(models.empty());
  const train::Evaluation evaluation = train::Evaluate(corpus, models, {true, false});
  for (const auto& model : models) {
    double truth_rmse = 0;
    const double floor = NoiseFloor(session, corpus, model.emotion, &model, &truth_rmse);
    const auto e = std::find_if(evaluation.emotions.begin(), evaluation.emotions.end(),
                                [&](const auto& x) { return x.emotion == model.emotion; });
    ASSERT_NE(e, evaluation.emotions.end());
    const double heldout = e->Find("cohen-massaro")->rmse_fapu;
    std::printf("%-9s noise floor %.3f FAPU, held-out %.3f FAPU (%.3f×), against truth %.3f FAPU\n", model.emotion.c_str(),
                floor, heldout, heldout / floor, truth_rmse);
    EXPECT_GT(heldout, 0.95 * floor) << model.emotion;  // below the floor would mean the test leaks the truth
  }
}

}  // namespace
}  // namespace facecap::test
