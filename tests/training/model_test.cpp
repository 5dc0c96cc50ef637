// PCA per emotion and the model file: known covariances come back with their variance shares,
// the variance rule picks the smallest K, models round-trip through JSON exactly, and bad model
// files name the key that is wrong.
#include <cmath>
#include <functional>
#include <random>

#include <Eigen/QR>
#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/fap_file.h"
#include "core/io/registry.h"
#include "core/mpeg4/fap_table.h"
#include "training/model.h"
#include "training/synthesis.h"
#include "training/synthesis_output.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

// Samples with independent axes of standard deviations `sd` along a random orthonormal basis.
Eigen::MatrixXd Gaussian(std::mt19937_64& rng, const Eigen::VectorXd& sd, int n, Eigen::MatrixXd* basis_out) {
  std::normal_distribution<double> normal;
  const auto d = sd.size();
  Eigen::MatrixXd random(d, d);
  for (Eigen::Index i = 0; i < random.size(); ++i) random.data()[i] = normal(rng);
  const Eigen::MatrixXd basis = Eigen::HouseholderQR<Eigen::MatrixXd>(random).householderQ();
  if (basis_out) *basis_out = basis;
  Eigen::MatrixXd samples(n, d);
  for (int r = 0; r < n; ++r) {
    Eigen::VectorXd z(d);
    for (Eigen::Index i = 0; i < d; ++i) z[i] = normal(rng) * sd[i];
    samples.row(r) = (basis * z).transpose() + Eigen::RowVectorXd::Constant(d, 3.0);
  }
  return samples;
}

TEST(Pca, RecoversComponentsAndVarianceShares) {
  auto rng = Rng(1);
  Eigen::VectorXd sd(5);
  sd << 10, 5, 2, 1, 0.5;
  Eigen::MatrixXd basis;
  const Eigen::MatrixXd samples = Gaussian(rng, sd, 20000, &basis);
  train::PcaOptions options;
  options.components = 3;
  const train::Pca pca = train::FitPca(samples, options);
  ASSERT_EQ(pca.count(), 3);
  const Eigen::VectorXd expected = sd.array().square() / sd.array().square().sum();
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(pca.explained_variance_ratio[i], expected[i], 0.01) << i;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(std::abs(pca.components.row(k).dot(basis.col(k))), 1.0, 2e-3) << k;
  EXPECT_NEAR(pca.mean.mean(), 3.0, 0.2);
  // Signs are fixed: the largest loading of each component is positive.
  for (int k = 0; k < 3; ++k) {
    Eigen::Index at = 0;
    pca.components.row(k).cwiseAbs().maxCoeff(&at);
    EXPECT_GT(pca.components(k, at), 0);
  }
  // Project / Reconstruct with all components is the identity.
  options.components = 5;
  const train::Pca full = train::FitPca(samples, options);
  EXPECT_LT((full.Reconstruct(full.Project(samples.topRows(10))) - samples.topRows(10)).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Pca, VarianceRulePicksTheSmallestK) {
  auto rng = Rng(2);
  Eigen::VectorXd sd(4);
  sd << 10, 3, 1, 0.1;  // shares ≈ 0.9083, 0.0817, 0.0091, 0.0001
  const Eigen::MatrixXd samples = Gaussian(rng, sd, 20000, nullptr);
  train::PcaOptions options;
  options.variance = 0.95;
  EXPECT_EQ(train::FitPca(samples, options).count(), 2);
  options.variance = 0.999;
  EXPECT_EQ(train::FitPca(samples, options).count(), 3);
  options.variance = 1.0;
  EXPECT_EQ(train::FitPca(samples, options).count(), 4);
  options.variance = 1.5;
  EXPECT_THROW(train::FitPca(samples, options), OptionsError);
  EXPECT_THROW(train::FitPca(Eigen::MatrixXd::Ones(10, 4), {}), Error);  // no variance
  Eigen::MatrixXd bad = samples.topRows(10);
  bad(3, 1) = std::nan("");
  EXPECT_THROW(train::FitPca(bad, {}), Error);
}

train::Model SmallModel() {
  auto rng = Rng(3);
  Eigen::VectorXd sd = Eigen::VectorXd::LinSpaced(38, 20, 1);
  train::PcaOptions options;
  options.components = 3;
  train::Model model;
  model.emotion = "happy";
  model.fps = 60;
  model.fap_ids = core::MarkerFapIds();
  model.fapu = core::Fapu{11.5, 64, 37.8, 24, 50};
  model.pca = train::FitPca(Gaussian(rng, sd, 500, nullptr), options);
  model.visemes = {"sil", "PBM", "AA"};
  for (int k = 0; k < 3; ++k) {
    train::ComponentModel c;
    c.coarticulation.target = {0.1 * k, -3.25, 7.5};
    c.coarticulation.dominance = {{1, 30, 40, 1}, {2.5, 55.5, 12, 0.75}, {0.5, 20, 20, 2}};
    c.frames_per_class = {100, 40, k == 2 ? 0 : 7};
    c.curve = {{0, 3.5, 4.0}, {1, 2.0, 2.5}, {2, 1.9, 2.6}};
    c.best_iteration = 1;
    c.iterations = 2;
    c.stop_reason = "early stopping";
    c.seconds = 0.25;
    model.components.push_back(c);
  }
  model.training.corpus = "corpus.h5";
  model.training.train_utterances = {"s001-happy-1"};
  model.training.validation_utterances = {"s002-happy-1"};
  model.training.train_frames = 500;
  model.training.seed = 7;
  return model;
}

TEST(ModelFile, RoundTripsExactly) {
  const train::Model model = SmallModel();
  const std::string text = train::ModelToJson(model);
  const train::Model back = train::ModelFromJson(text, "m.json");
  EXPECT_EQ(train::ModelToJson(back), text);  // doubles are written with round-trip precision
  EXPECT_EQ(back.pca.components, model.pca.components);
  EXPECT_EQ(back.components[1].coarticulation.dominance[1].theta, 55.5);
  EXPECT_FALSE(back.ClassFitted(2));  // component 2 never saw AA
  EXPECT_TRUE(back.ClassFitted(1));
  TempDir dir;
  train::SaveModel(model, dir / "happy.json");
  EXPECT_EQ(train::ModelToJson(train::LoadModel(dir / "happy.json")), text);
}

void ExpectBadModel(const std::string& text, const std::string& needle) {
  try {
    train::ModelFromJson(text, "bad.json");
    ADD_FAILURE() << "accepted a model with " << needle;
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
  }
}

TEST(ModelFile, BadFilesNameTheKey) {
  const std::string good = train::ModelToJson(SmallModel());
  auto with = [&](const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json j = nlohmann::json::parse(good);
    edit(j);
    return j.dump();
  };
  ExpectBadModel(with([](auto& j) { j["version"] = 2; }), "version");
  ExpectBadModel(with([](auto& j) { j["format"] = "something-else"; }), "format");
  ExpectBadModel(with([](auto& j) { j.erase("pca"); }), "pca");
  ExpectBadModel(with([](auto& j) { j["pca"]["mean"].erase(0); }), "pca.mean");
  ExpectBadModel(with([](auto& j) { j["coarticulation"]["components"][1]["theta"][2] = -1; }),
                 "coarticulation.components[1].theta[2]");
  ExpectBadModel(with([](auto& j) { j["coarticulation"]["components"][0]["alpha"][0] = 4.5; }), "alpha[0]");
  ExpectBadModel(with([](auto& j) { j["coarticulation"]["components"][0].erase("magnitude"); }), "magnitude");
  ExpectBadModel(with([](auto& j) { j["coarticulation"]["components"].erase(2); }), "coarticulation.components");
  ExpectBadModel(with([](auto& j) { j["fap_ids"][0] = 1; }), "fap_ids");
  ExpectBadModel(with([](auto& j) { j["training"].erase("components"); }), "training.components");
  ExpectBadModel(good.substr(0, good.size() / 2), "valid JSON");
  ExpectBadModel("[1, 2]", "object");
  ExpectBadModel(R"({"format": "facecap-model", "version": 1e999})", "numbers a double can hold");  // found by fuzzing
}

TEST(Synthesis, UnseenVisemesFallBackWithoutNaN) {
  const train::Model model = SmallModel();  // AA (class 2) unseen by component 2
  const std::vector<core::Segment> segments{{0, 0.3, 0}, {0.3, 0.4, 1}, {0.4, 0.55, 2}, {0.55, 0.7, 1}, {0.7, 1.0, 0}};
  const auto result = train::Synthesize(model, segments, 60);
  ASSERT_EQ(result.faps.rows(), 60);
  EXPECT_TRUE(result.faps.allFinite());
  ASSERT_EQ(result.unseen, std::vector<std::string>{"AA"});
  // The AA stretch is bridged by its PBM neighbours: inside it, component 0 equals PBM's target
  // blended with silence only, i.e. identical to a synthesis without the AA segment.
  const std::vector<core::Segment> without{{0, 0.3, 0}, {0.3, 0.4, 1}, {0.55, 0.7, 1}, {0.7, 1.0, 0}};
  const auto bridged = train::Synthesize(model, without, 60);
  EXPECT_LT((bridged.scores - result.scores).cwiseAbs().maxCoeff(), 1e-12);
  // Only unseen classes: the PCA mean.
  const auto mean_only = train::Synthesize(model, {{0, 1.0, 2}}, 10);
  for (Eigen::Index f = 0; f < 10; ++f) EXPECT_LT((mean_only.faps.row(f).transpose() - model.pca.mean).norm(), 1e-12);
  EXPECT_THROW(train::Synthesize(model, segments, 0), Error);
  EXPECT_THROW(train::Synthesize(model, {{0, 1.0, 7}}, 10), Error);
}

TEST(Synthesis, EmotionBlendMixesTheTwoSynthesesFapByFap) {
  const train::Model happy = SmallModel();
  train::Model sad = SmallModel();
  sad.emotion = "sad";
  for (int k = 0; k < 3; ++k) sad.components[k].coarticulation.target = {-0.2 * k, 4.0, -6.0 + k};
  sad.components[0].frames_per_class[2] = 0;  // sad never saw AA in component 0 either
  const std::vector<core::Segment> segments{{0, 0.3, 0}, {0.3, 0.45, 1}, {0.45, 0.6, 2}, {0.6, 1.0, 0}};
  const auto a = train::Synthesize(happy, segments, 60);
  const auto b = train::Synthesize(sad, segments, 60);
  ASSERT_GT((a.faps - b.faps).cwiseAbs().maxCoeff(), 0.1);  // the two emotions differ
  const auto blend = train::SynthesizeBlended(happy, sad, 0.3, segments, 60);
  EXPECT_LT((blend.faps - (0.7 * a.faps + 0.3 * b.faps)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(blend.scores, a.scores);
  EXPECT_EQ(blend.unseen, std::vector<std::string>{"AA"});  // listed once
  EXPECT_EQ(train::SynthesizeBlended(happy, sad, 0.0, segments, 60).faps, a.faps);
  EXPECT_LT((train::SynthesizeBlended(happy, sad, 1.0, segments, 60).faps - b.faps).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(train::BlendName(happy, sad), "happy+sad");
  // Models that do not share classes or frame rate, and weights outside [0, 1], are refused.
  train::Model other_rate = sad;
  other_rate.fps = 50;
  try {
    train::SynthesizeBlended(happy, other_rate, 0.5, segments, 60);
    ADD_FAILURE() << "blended models of different frame rates";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the sad model has other viseme classes or frame rate"), std::string::npos)
        << e.what();
  }
  train::Model other_classes = sad;
  other_classes.visemes = {"sil", "PBM", "EE"};
  EXPECT_THROW(train::SynthesizeBlended(happy, other_classes, 0.5, segments, 60), Error);
  EXPECT_THROW(train::SynthesizeBlended(happy, sad, 1.5, segments, 60), Error);
  EXPECT_THROW(train::SynthesizeBlended(happy, sad, std::nan(""), segments, 60), Error);
}

// The one synthesis workflow (facecap synth, the studio, the demo): the same FAPs as the
// library call, the files asked for, and the requests it refuses.
TEST(Synthesis, WorkflowRunsAndWritesWhatWasAskedFor) {
  const train::Model happy = SmallModel();
  train::Model sad = SmallModel();
  sad.emotion = "sad";
  for (int k = 0; k < 3; ++k) sad.components[k].coarticulation.target = {-0.2 * k, 4.0, -6.0 + k};
  const std::vector<core::Segment> segments{{0, 0.3, 0}, {0.3, 0.45, 1}, {0.6, 1.0, 0}};
  train::SynthesisRequest request;
  request.model = &happy;
  request.segments = segments;
  request.frames = 60;
  const train::SynthesisRun run = train::RunSynthesis(request);
  EXPECT_EQ(run.name, "happy");
  EXPECT_FALSE(run.spoken);
  EXPECT_EQ(run.result.faps, train::Synthesize(happy, segments, 60).faps);
  request.blend_with = &sad;
  request.blend_weight = 0.25;
  const train::SynthesisRun blended = train::RunSynthesis(request);
  EXPECT_EQ(blended.name, "happy+sad");
  EXPECT_EQ(blended.result.faps, train::SynthesizeBlended(happy, sad, 0.25, segments, 60).faps);
  // One model's FAPs are its scores' reconstruction (so markers may be made from the scores); a
  // blend's are not.
  ASSERT_TRUE(run.result.faps_from_scores);
  const Eigen::MatrixXd reconstructed = (run.result.scores * happy.pca.components).rowwise() + happy.pca.mean.transpose();
  EXPECT_LT((reconstructed - run.result.faps).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GT(run.result.faps.cwiseAbs().maxCoeff(), 0.1);
  EXPECT_FALSE(blended.result.faps_from_scores);

  test::TempDir dir;
  train::SynthesisFiles files;
  files.fap = dir / "out" / "a.fap";
  files.csv = dir / "out" / "a.csv";
  train::WriteSynthesisFiles(happy, run, files);
  const core::FapSequence fap = io::ReadFap(files.fap);
  EXPECT_EQ(fap.frame_count(), 60);
  EXPECT_EQ(fap.name, "happy");
  EXPECT_TRUE(std::filesystem::exists(files.csv));
  // Audio and labels come from text only; a request needs a model and exactly one of text and segments.
  const train::SynthesisFiles all = train::SynthesisFiles::AllIn(dir / "b", "happy", /*with_speech=*/true);
  EXPECT_EQ(all.audio, dir / "b" / "happy.wav");
  EXPECT_THROW(train::WriteSynthesisFiles(happy, run, all), Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "b" / "happy.fap"));  // refused before anything is written
  train::SynthesisRequest no_model;
  no_model.segments = segments;
  no_model.frames = 60;
  EXPECT_THROW(train::RunSynthesis(no_model), Error);
  train::SynthesisRequest both = request;
  both.text = "hej";
  EXPECT_THROW(train::RunSynthesis(both), Error);
}

// A synthesis name is fresh when no synthesis file of it exists: the studio never overwrites one.
TEST(Synthesis, FreshStemsSkipEveryNameWithAFile) {
  test::TempDir dir;
  EXPECT_EQ(train::FreshSynthesisStem(dir.path(), "happy"), "happy");
  test::WriteText(dir / "happy.wav", "x");  // any one of its files takes the name
  EXPECT_EQ(train::FreshSynthesisStem(dir.path(), "happy"), "happy-2");
  test::WriteText(dir / "happy-2.TextGrid", "x");
  test::WriteText(dir / "happy-3.c3d", "x");
  EXPECT_EQ(train::FreshSynthesisStem(dir.path(), "happy"), "happy-4");
  test::WriteText(dir / "happy-4.json", "x");  // not a synthesis file
  EXPECT_EQ(train::FreshSynthesisStem(dir.path(), "happy"), "happy-4");
  EXPECT_EQ(train::FreshSynthesisStem(dir.path(), "happy+sad"), "happy+sad");
  EXPECT_EQ(train::FreshSynthesisStem(dir / "missing", "sad"), "sad");
}

TEST(SynthesisRequest, LabelFilesGiveTheirSegmentsAndFramesUpToTwoHours) {
  const train::Model model = SmallModel();
  test::TempDir dir;
  // Phones (espeak-sv) on a "phones" tier beside a words tier: p and m fall in PBM, A: in AA.
  core::Annotation labels;
  labels.end_s = 1.0;
  labels.tiers.push_back({"words", core::TierKind::kInterval, 0.0, 1.0, {{0.0, 1.0, "pam"}}, {}});
  labels.tiers.push_back({"phones", core::TierKind::kInterval, 0.0, 1.0,
                          {{0.0, 0.2, ""}, {0.2, 0.35, "p"}, {0.35, 0.6, "A:"}, {0.6, 0.7, "m"}, {0.7, 1.0, ""}}, {}});
  io::WriteAnnotation(labels, dir / "a.TextGrid");
  train::SynthesisRequest request;
  request.model = &model;
  train::SetSegmentsFromLabels(request, dir / "a.TextGrid", core::PhoneSet::kEspeakSwedish);
  ASSERT_EQ(request.segments.size(), 5u);
  EXPECT_EQ(request.segments[1].viseme, model.ClassIndex("PBM"));
  EXPECT_EQ(request.segments[2].viseme, model.ClassIndex("AA"));
  EXPECT_EQ(request.segments[4].viseme, 0);
  EXPECT_EQ(request.frames, 60);  // 1.0 s at 60 Hz, ending on a frame time
  EXPECT_DOUBLE_EQ(request.segments[3].end_s, 0.7);

  // The paper's whole corpus (1 961 s) is one request; past two hours is refused naming the file.
  labels.end_s = labels.tiers[0].end_s = labels.tiers[1].end_s = 7300;
  labels.tiers[0].intervals.back().end_s = 7300;
  labels.tiers[1].intervals.back().end_s = 7300;
  io::WriteAnnotation(labels, dir / "long.TextGrid");
  try {
    train::SetSegmentsFromLabels(request, dir / "long.TextGrid", core::PhoneSet::kEspeakSwedish);
    FAIL() << "labels ending at 7300 s accepted";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("long.TextGrid"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("7200"), std::string::npos) << e.what();
  }
  labels.end_s = labels.tiers[0].end_s = labels.tiers[1].end_s = 1961;
  labels.tiers[0].intervals.back().end_s = 1961;
  labels.tiers[1].intervals.back().end_s = 1961;
  io::WriteAnnotation(labels, dir / "corpus.TextGrid");
  train::SetSegmentsFromLabels(request, dir / "corpus.TextGrid", core::PhoneSet::kEspeakSwedish);
  EXPECT_EQ(request.frames, 1961 * 60);
  EXPECT_NO_THROW(request.Check());
}

}  // namespace
}  // namespace facecap::test
