// The utterance-centred (dynamic) RMSE and the error bands of training/error_decomposition.h,
// on hand-made trajectories and through Evaluate; and, with a realistic session given through the
// environment, the measurements of docs/model.md ("What the held-out error is made of").
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numbers>
#include <sstream>

#include "core/error.h"
#include "prep/corpus_reader.h"
#include "prep/pipeline.h"
#include "sim/simulator.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"
#include "training/error_decomposition.h"
#include "training/evaluation.h"
#include "training/model.h"
#include "training/trainer.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using train::ErrorBands;

// frames × 2 at 60 Hz: column 0 a sine of `hz`, column 1 its cosine, amplitude `a`.
Eigen::MatrixXd Waves(int frames, double hz, double a) {
  Eigen::MatrixXd x(frames, 2);
  for (int f = 0; f < frames; ++f) {
    const double phase = 2 * std::numbers::pi * hz * f / 60.0;
    x(f, 0) = a * std::sin(phase);
    x(f, 1) = a * std::cos(phase);
  }
  return x;
}

std::vector<double> Times(int frames) {
  std::vector<double> t(static_cast<std::size_t>(frames));
  for (int f = 0; f < frames; ++f) t[static_cast<std::size_t>(f)] = f / 60.0;
  return t;
}

TEST(UtteranceCentredRmse, IgnoresAPerUtteranceOffsetThatThePlainRmseSees) {
  // Two utterances of whole 2 Hz periods (120 and 90 frames); the measurement is the prediction
  // plus a constant offset per utterance and FAP: (3, −1) and (−2, 4) FAPU.
  const Eigen::MatrixXd a = Waves(120, 2.0, 10.0), b = Waves(90, 2.0, 10.0);
  Eigen::MatrixXd ma = a, mb = b;
  ma.col(0).array() += 3.0;
  ma.col(1).array() -= 1.0;
  mb.col(0).array() -= 2.0;
  mb.col(1).array() += 4.0;
  const std::vector<Eigen::MatrixXd> predicted{a, b}, measured{ma, mb};
  // Plain: sqrt((120·(9 + 1) + 90·(4 + 16)) / (210·2)).
  EXPECT_NEAR(train::PooledRmse(predicted, measured), std::sqrt((120.0 * 10 + 90.0 * 20) / 420.0), 1e-12);
  EXPECT_NEAR(train::UtteranceCentredRmse(predicted, measured), 0.0, 1e-12);

  // A wrong amplitude (12 instead of 10) is movement error: both see it, the dynamic one only it.
  // Over whole periods the error 2·sin has RMS 2/√2 and is orthogonal to the offsets.
  const std::vector<Eigen::MatrixXd> louder{Waves(120, 2.0, 12.0), Waves(90, 2.0, 12.0)};
  EXPECT_NEAR(train::UtteranceCentredRmse(louder, measured), std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(train::PooledRmse(louder, measured), std::sqrt((120.0 * 10 + 90.0 * 20) / 420.0 + 2.0), 1e-9);

  const ErrorBands bands = train::SplitErrorBands(louder, measured, {Times(120), Times(90)});
  EXPECT_NEAR(bands.total, train::PooledRmse(louder, measured), 1e-12);
  EXPECT_NEAR(bands.offset, std::sqrt((120.0 * 10 + 90.0 * 20) / 420.0), 1e-9);
  EXPECT_NEAR(bands.centred, std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(bands.total * bands.total, bands.offset * bands.offset + bands.centred * bands.centred, 1e-9);

  EXPECT_THROW(train::PooledRmse({a}, {Eigen::MatrixXd(a.rows(), 3)}), Error);
  EXPECT_THROW(train::UtteranceCentredRmse({a, b}, {ma}), Error);
}

TEST(ErrorBands, SlowDriftAndSpeechBandSeparateAtTheCutoff) {
  // 30 s of residual: a 0.2 Hz drift of amplitude 6 and a 6 Hz movement of amplitude 2, plus a
  // constant 5. The Gaussian passes exp(−(2πfσ)²/2) with σ = √(2 ln 2)/(2π·1 Hz).
  const int frames = 1800;
  Eigen::MatrixXd residual = Waves(frames, 0.2, 6.0) + Waves(frames, 6.0, 2.0);
  residual.array() += 5.0;
  const std::vector<Eigen::MatrixXd> predicted{residual}, reference{Eigen::MatrixXd::Zero(frames, 2)};
  const ErrorBands bands = train::SplitErrorBands(predicted, reference, {Times(frames)}, 1.0);
  const double sigma = std::sqrt(2 * std::numbers::ln2) / (2 * std::numbers::pi);
  const auto gain = [&](double hz) { return std::exp(-0.5 * std::pow(2 * std::numbers::pi * hz * sigma, 2)); };
  EXPECT_NEAR(bands.offset, 5.0, 0.05);  // 30 s hold 6 whole drift periods: the mean is the constant
  EXPECT_NEAR(bands.slow, gain(0.2) * 6.0 / std::sqrt(2.0), 0.05);
  EXPECT_NEAR(bands.speech, std::hypot((1 - gain(0.2)) * 6.0, 2.0) / std::sqrt(2.0), 0.05);

  // The cutoff is where half the amplitude passes (away from the ends).
  const Eigen::MatrixXd tone = Waves(frames, 1.0, 1.0);
  const Eigen::MatrixXd low = train::GaussianLowPass(tone, Times(frames), 1.0);
  EXPECT_NEAR(low.middleRows(300, 1200).col(0).cwiseAbs().maxCoeff(), 0.5, 0.01);
  EXPECT_THROW(train::GaussianLowPass(tone, Times(frames), 0.0), Error);
  EXPECT_THROW(train::GaussianLowPass(tone, Times(10), 1.0), Error);
}

TEST(ShiftVisemeBoundaries, MovesInnerBoundariesAndKeepsTheEnds) {
  prep::Corpus corpus;
  prep::CorpusUtterance u;
  u.visemes = {{0.0, 0.10, "sil"}, {0.10, 0.13, "p"}, {0.13, 0.40, "a"}, {0.40, 1.0, "sil"}};
  corpus.utterances.push_back(u);
  train::ShiftVisemeBoundaries(corpus, -0.12);
  const auto& v = corpus.utterances.front().visemes;
  EXPECT_DOUBLE_EQ(v[0].start_s, 0.0);
  EXPECT_DOUBLE_EQ(v[0].end_s, 0.0);   // clamped at the first start: a zero-length segment
  EXPECT_DOUBLE_EQ(v[1].start_s, 0.0);
  EXPECT_NEAR(v[1].end_s, 0.01, 1e-12);
  EXPECT_NEAR(v[2].end_s, 0.28, 1e-12);
  EXPECT_NEAR(v[3].start_s, 0.28, 1e-12);
  EXPECT_DOUBLE_EQ(v[3].end_s, 1.0);
  EXPECT_THROW(train::ShiftVisemeBoundaries(corpus, std::nan("")), Error);
}

TEST(RemoveTrainingUtteranceOffsets, GivesEachTrainingUtteranceItsEmotionsMeanAndLeavesTestOnes) {
  prep::Corpus corpus;
  const auto utterance = [](const std::string& split, double level, int frames) {
    prep::CorpusUtterance u;
    u.emotion = "happy";
    u.split = split;
    u.faps = Waves(frames, 2.0, 1.0);
    u.faps.array() += level;
    return u;
  };
  corpus.utterances = {utterance("train", 3.0, 60), utterance("train", -1.0, 30), utterance("test", 7.0, 30)};
  corpus.utterances[1].faps(5, 0) = std::nan("");  // an unusable frame: not in any mean, stays missing
  const Eigen::MatrixXd test_before = corpus.utterances[2].faps;
  // Usable frames: 60 at level 3 and 29 at level −1 (column 0 of the second lost one frame of
  // its sine, so its mean moves by −sin(2π·2·5/60)/29).
  const double second_mean = -1.0 - std::sin(2 * std::numbers::pi * 2 * 5 / 60.0) / 29;
  const double level = (60 * 3.0 + 29 * second_mean) / 89;
  train::RemoveTrainingUtteranceOffsets(corpus);
  for (int i = 0; i < 2; ++i) {
    const auto& f = corpus.utterances[static_cast<std::size_t>(i)].faps;
    std::vector<std::int64_t> rows;
    for (Eigen::Index r = 0; r < f.rows(); ++r)
      if (f.row(r).allFinite()) rows.push_back(r);
    EXPECT_NEAR(train::SelectRows(f, rows).col(0).mean(), level, 1e-9) << i;
  }
  EXPECT_TRUE(std::isnan(corpus.utterances[1].faps(5, 0)));
  // The movement is kept: the first utterance's sine is only moved.
  EXPECT_NEAR(corpus.utterances[0].faps(5, 0) - corpus.utterances[0].faps(0, 0), std::sin(std::numbers::pi / 3), 1e-12);
  EXPECT_EQ(corpus.utterances[2].faps, test_before);
}

// Through Evaluate: adding a constant per test utterance and FAP to the measured FAPs (the
// models and the baselines' class means, fitted on the training split, do not change) moves the
// plain RMSE of every method and leaves the dynamic RMSE where it was.
TEST(EvaluationDynamicRmse, AnOffsetPerTestUtteranceChangesThePlainRmseOnly) {
  TempDir dir;
  auto options = SmallSession(dir / "s", 8, {core::Emotion::kNeutral}, Seed());
  sim::Simulate(options);
  prep::PrepOptions prep;
  prep.export_split.test_sentences_per_emotion = 3;
  prep::RunPrep(dir / "s", prep);
  const prep::Corpus corpus = prep::ReadCorpus(dir / "s" / "corpus.h5");
  train::TrainOptions quick;
  quick.pca.components = 3;
  quick.fit.max_iterations = 4;
  const auto models = train::TrainModels(corpus, quick);
  train::EvalOptions eval;
  eval.recognition = false;
  eval.keep_predictions = true;
  const auto before = train::Evaluate(corpus, models, eval);

  prep::Corpus shifted = corpus;
  std::mt19937_64 rng = Rng(18);
  std::normal_distribution<double> offset(0.0, 20.0);
  for (auto& u : shifted.utterances)
    if (u.split == "test")
      for (Eigen::Index f = 0; f < u.faps.cols(); ++f) u.faps.col(f).array() += offset(rng);
  const auto after = train::Evaluate(shifted, models, eval);

  const auto& e0 = before.emotions.front();
  const auto& e1 = after.emotions.front();
  ASSERT_EQ(e0.methods.size(), 3u);
  ASSERT_EQ(e0.held_out.utterances.size(), 3u);
  for (std::size_t m = 0; m < e0.methods.size(); ++m) {
    SCOPED_TRACE(e0.methods[m].method);
    // As defined: per utterance and FAP the mean residual removed, pooled over every value.
    double sum = 0, values = 0;
    for (std::size_t u = 0; u < e0.held_out.measured.size(); ++u) {
      const Eigen::MatrixXd residual = e0.held_out.predicted[m][u] - e0.held_out.measured[u];
      for (Eigen::Index f = 0; f < residual.cols(); ++f) {
        const double mean = residual.col(f).mean();
        for (Eigen::Index r = 0; r < residual.rows(); ++r) sum += std::pow(residual(r, f) - mean, 2);
        values += static_cast<double>(residual.rows());
      }
    }
    EXPECT_NEAR(e0.methods[m].dynamic_rmse_fapu, std::sqrt(sum / values), 1e-9);
    EXPECT_LT(e0.methods[m].dynamic_rmse_fapu, e0.methods[m].rmse_fapu);
    EXPECT_NEAR(e1.methods[m].dynamic_rmse_fapu, e0.methods[m].dynamic_rmse_fapu, 1e-9);
    EXPECT_GT(e1.methods[m].rmse_fapu, e0.methods[m].rmse_fapu + 5.0);  // offsets of σ 20 FAPU
  }
  const auto json = before.ToJson();
  EXPECT_DOUBLE_EQ(json["emotions"][0]["methods"][0]["dynamic_rmse_fapu"].get<double>(), e0.methods[0].dynamic_rmse_fapu);
}

// ---- Measurements on the realistic actor (docs/model.md, "What the held-out error is made of") --
// Skipped unless the environment names the data; they print the tables and assert only what holds
// by construction, the figures being measurements, not pass/fail bounds.

struct MethodParts {
  std::string method;
  ErrorBands measured, truth;  // the prediction against the measured FAPs and against the noise-free truth
};
struct EmotionParts {
  std::string emotion;
  ErrorBands noise;  // the measured FAPs against the truth
  std::vector<MethodParts> methods;
};

std::vector<EmotionParts> Decompose(const fs::path& session, const prep::Corpus& corpus, const train::Evaluation& evaluation) {
  std::vector<EmotionParts> out;
  for (const auto& e : evaluation.emotions) {
    const auto& held = e.held_out;
    std::vector<Eigen::MatrixXd> truth;
    std::vector<std::vector<double>> times;
    for (std::size_t u = 0; u < held.utterances.size(); ++u) {
      const Csv csv = ReadCsv(session / "truth" / held.utterances[u] / "faps.csv");
      const auto& rows = held.rows[u];
      Eigen::MatrixXd t(static_cast<Eigen::Index>(rows.size()), held.measured[u].cols());
      std::vector<double> time;
      for (std::size_t r = 0; r < rows.size(); ++r) {
        t.row(static_cast<Eigen::Index>(r)) = csv.values.row(rows[r]).tail(t.cols());
        time.push_back(static_cast<double>(rows[r]) / corpus.fps);
      }
      truth.push_back(std::move(t));
      times.push_back(std::move(time));
    }
    EmotionParts parts{e.emotion, train::SplitErrorBands(held.measured, truth, times), {}};
    for (std::size_t m = 0; m < e.methods.size(); ++m) {
      parts.methods.push_back({e.methods[m].method, train::SplitErrorBands(held.predicted[m], held.measured, times),
                               train::SplitErrorBands(held.predicted[m], truth, times)});
      const auto& b = parts.methods.back().measured;
      EXPECT_NEAR(b.total * b.total, b.offset * b.offset + b.centred * b.centred, 1e-6 * b.total * b.total);
      EXPECT_NEAR(b.total, e.methods[m].rmse_fapu, 1e-9 * b.total);
      EXPECT_NEAR(b.centred, e.methods[m].dynamic_rmse_fapu, 1e-9 * b.total);
    }
    out.push_back(std::move(parts));
  }
  return out;
}

std::string Bands(const ErrorBands& b) {
  char text[96];
  std::snprintf(text, sizeof text, "%6.2f %6.2f %6.2f %6.2f %6.2f", b.total, b.offset, b.centred, b.slow, b.speech);
  return text;
}

void PrintParts(const std::vector<EmotionParts>& parts, bool per_emotion) {
  std::printf("%-9s %-19s | vs measured: total offset centred slow speech | vs truth: total offset centred slow speech\n",
              "emotion", "method");
  std::map<std::string, std::pair<ErrorBands, ErrorBands>> mean;  // per method, the mean over emotions
  ErrorBands noise;
  const auto add = [&](ErrorBands& to, const ErrorBands& b) {
    const double n = static_cast<double>(parts.size());
    to.total += b.total / n, to.offset += b.offset / n, to.centred += b.centred / n, to.slow += b.slow / n, to.speech += b.speech / n;
  };
  for (const auto& e : parts) {
    add(noise, e.noise);
    if (per_emotion) std::printf("%-9s %-19s | %s |\n", e.emotion.c_str(), "measured-vs-truth", Bands(e.noise).c_str());
    for (const auto& m : e.methods) {
      if (per_emotion)
        std::printf("%-9s %-19s | %s | %s\n", e.emotion.c_str(), m.method.c_str(), Bands(m.measured).c_str(),
                    Bands(m.truth).c_str());
      add(mean[m.method].first, m.measured);
      add(mean[m.method].second, m.truth);
    }
  }
  std::printf("%-9s %-19s | %s |\n", "mean", "measured-vs-truth", Bands(noise).c_str());
  for (const auto& [method, b] : mean)
    if (method != "neutral-model")  // present for some emotions only: its mean would mislead
      std::printf("%-9s %-19s | %s | %s\n", "mean", method.c_str(), Bands(b.first).c_str(), Bands(b.second).c_str());
}

std::vector<double> NumbersFromEnv(const char* name, std::vector<double> fallback) {
  const char* text = std::getenv(name);
  if (!text) return fallback;
  std::vector<double> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) out.push_back(std::stod(item));
  return out;
}

std::vector<train::Model> LoadModels(const fs::path& dir) {
  std::vector<train::Model> models;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().extension() == ".json") models.push_back(train::LoadModel(entry.path()));
  std::sort(models.begin(), models.end(), [](const auto& a, const auto& b) { return a.emotion < b.emotion; });
  return models;
}

train::EvalOptions KeepPredictions() {
  train::EvalOptions options;
  options.allow_unseen_visemes = true;
  options.recognition = false;
  options.keep_predictions = true;
  return options;
}

// FACECAP_REALISTIC_SESSION=<prepped session> FACECAP_REALISTIC_MODELS=<facecap train --out>.
TEST(RealisticErrorSources, HeldOutErrorByPart) {
  const char* session = std::getenv("FACECAP_REALISTIC_SESSION");
  const char* models_dir = std::getenv("FACECAP_REALISTIC_MODELS");
  if (!session || !models_dir) GTEST_SKIP() << "set FACECAP_REALISTIC_SESSION and FACECAP_REALISTIC_MODELS to measure";
  const prep::Corpus corpus = prep::ReadCorpus(fs::path(session) / "corpus.h5");
  const auto models = LoadModels(models_dir);
  ASSERT_FALSE(models.empty());
  train::Evaluation evaluation = train::Evaluate(corpus, models, KeepPredictions());
  PrintParts(Decompose(session, corpus, evaluation), true);
  // The model predicts its K PCA components only; the baselines all 38 FAPs. Each prediction and
  // the measurement itself restricted to the K components, against the measurement: how much of
  // the gap is the truncation rather than the dynamics.
  for (std::size_t i = 0; i < evaluation.emotions.size(); ++i) {
    auto& held = evaluation.emotions[i].held_out;
    const auto& pca = models[i].pca;
    ASSERT_EQ(models[i].emotion, evaluation.emotions[i].emotion);
    const auto restrict = [&](const Eigen::MatrixXd& x) { return Eigen::MatrixXd(pca.Reconstruct(pca.Project(x))); };
    std::vector<std::vector<double>> times;
    std::vector<Eigen::MatrixXd> measured_k;
    for (std::size_t u = 0; u < held.measured.size(); ++u) {
      std::vector<double> t;
      for (const auto row : held.rows[u]) t.push_back(static_cast<double>(row) / corpus.fps);
      times.push_back(std::move(t));
      measured_k.push_back(restrict(held.measured[u]));
    }
    // Where the error is: frames labelled silence (class 0: pre/post roll, pauses) and speech.
    std::vector<std::vector<bool>> silent(held.measured.size());
    double silent_frames = 0, frames = 0;
    for (std::size_t u = 0; u < held.measured.size(); ++u) {
      const auto it = std::find_if(corpus.utterances.begin(), corpus.utterances.end(),
                                   [&](const auto& x) { return x.id == held.utterances[u]; });
      ASSERT_NE(it, corpus.utterances.end());
      const auto segments = train::SegmentsOf(*it);
      std::size_t s = 0;
      for (const auto row : held.rows[u]) {
        const double t = static_cast<double>(row) / corpus.fps;
        while (s + 1 < segments.size() && segments[s].end_s <= t) ++s;
        silent[u].push_back(segments[s].viseme == 0);
        silent_frames += segments[s].viseme == 0;
        frames += 1;
      }
    }
    std::printf("%-9s silence %.0f %% of frames; RMSE silence / speech:", evaluation.emotions[i].emotion.c_str(),
                100 * silent_frames / frames);
    for (std::size_t m = 0; m < held.predicted.size(); ++m) {
      double sums[2] = {0, 0}, counts[2] = {0, 0};
      for (std::size_t u = 0; u < held.measured.size(); ++u)
        for (std::size_t r = 0; r < silent[u].size(); ++r) {
          const auto k = static_cast<Eigen::Index>(r);
          sums[silent[u][r] ? 0 : 1] += (held.predicted[m][u].row(k) - held.measured[u].row(k)).squaredNorm();
          counts[silent[u][r] ? 0 : 1] += static_cast<double>(held.measured[u].cols());
        }
      std::printf("  %s %.2f / %.2f", evaluation.emotions[i].methods[m].method.c_str(), std::sqrt(sums[0] / counts[0]),
                  std::sqrt(sums[1] / counts[1]));
    }
    std::printf("\n");
    std::printf("%-9s %-19s | %s |\n", evaluation.emotions[i].emotion.c_str(), "measured in K PCs",
                Bands(train::SplitErrorBands(measured_k, held.measured, times)).c_str());
    for (std::size_t m = 1; m < held.predicted.size(); ++m) {
      for (auto& p : held.predicted[m]) p = restrict(p);
      std::printf("%-9s %-19s | %s |\n", evaluation.emotions[i].emotion.c_str(),
                  (evaluation.emotions[i].methods[m].method + " in K").c_str(),
                  Bands(train::SplitErrorBands(held.predicted[m], held.measured, times)).c_str());
    }
  }
}

// The same figures on the training sentences (in-sample): does the model lose to the baselines
// because it fits the training data worse (the model class or the fit), or because it generalises worse?
TEST(RealisticErrorSources, InSample) {
  const char* session = std::getenv("FACECAP_REALISTIC_SESSION");
  const char* models_dir = std::getenv("FACECAP_REALISTIC_MODELS");
  if (!session || !models_dir) GTEST_SKIP() << "set FACECAP_REALISTIC_SESSION and FACECAP_REALISTIC_MODELS to measure";
  prep::Corpus corpus = prep::ReadCorpus(fs::path(session) / "corpus.h5");
  const auto models = LoadModels(models_dir);
  // The training utterances scored as if held out: copies marked "test"; the real test ones set aside.
  const std::size_t n = corpus.utterances.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (corpus.utterances[i].split == "test") {
      corpus.utterances[i].split = "set-aside";
      continue;
    }
    prep::CorpusUtterance copy = corpus.utterances[i];
    copy.split = "test";
    corpus.utterances.push_back(std::move(copy));
  }
  PrintParts(Decompose(session, corpus, train::Evaluate(corpus, models, KeepPredictions())), false);
}

// What a fit that cannot absorb per-take offsets would give: every training utterance's FAPs
// moved so that its per-FAP mean is the mean of its emotion's training frames (its own offset
// removed), the models and the baselines' class means fitted on that, scored on the untouched
// test sentences. Emotions: FACECAP_SHIFT_EMOTIONS (default all).
TEST(RealisticErrorSources, TrainingWithoutPerUtteranceOffsets) {
  const char* session = std::getenv("FACECAP_REALISTIC_SESSION");
  if (!session) GTEST_SKIP() << "set FACECAP_REALISTIC_SESSION to measure";
  const prep::Corpus corpus = prep::ReadCorpus(fs::path(session) / "corpus.h5");
  train::TrainOptions options;
  if (const char* emotions = std::getenv("FACECAP_SHIFT_EMOTIONS")) {
    std::stringstream list(emotions);
    for (std::string e; std::getline(list, e, ',');) options.emotions.push_back(e);
  }
  prep::Corpus centred = corpus;
  train::RemoveTrainingUtteranceOffsets(centred);
  std::printf("models and class means fitted as recorded:\n");
  PrintParts(Decompose(session, corpus, train::Evaluate(corpus, train::TrainModels(corpus, options), KeepPredictions())), false);
  std::printf("fitted on training utterances without their own offsets:\n");
  PrintParts(Decompose(session, centred, train::Evaluate(centred, train::TrainModels(centred, options), KeepPredictions())),
             false);
}

// Every viseme boundary moved by each of FACECAP_SHIFTS_MS (default −60,−40,−20,0,20; negative:
// the labels earlier), the models retrained (emotions FACECAP_SHIFT_EMOTIONS, default neutral and
// happy) and evaluated on the shifted labels; and the unshifted models evaluated on shifted test
// labels. If the movements lead the labels, a label-driven model gains from earlier labels.
TEST(RealisticErrorSources, LabelShift) {
  const char* session = std::getenv("FACECAP_REALISTIC_SESSION");
  if (!session) GTEST_SKIP() << "set FACECAP_REALISTIC_SESSION to measure";
  const prep::Corpus corpus = prep::ReadCorpus(fs::path(session) / "corpus.h5");
  train::TrainOptions options;
  const char* emotions = std::getenv("FACECAP_SHIFT_EMOTIONS");
  std::stringstream list(emotions ? emotions : "neutral,happy");
  for (std::string e; std::getline(list, e, ',');) options.emotions.push_back(e);
  const auto unshifted = train::TrainModels(corpus, options);
  for (double shift_ms : NumbersFromEnv("FACECAP_SHIFTS_MS", {-60, -40, -20, 0, 20})) {
    prep::Corpus shifted = corpus;
    train::ShiftVisemeBoundaries(shifted, shift_ms / 1000);
    std::printf("\nlabels shifted by %+.0f ms, retrained:\n", shift_ms);
    PrintParts(Decompose(session, shifted, train::Evaluate(shifted, train::TrainModels(shifted, options), KeepPredictions())),
               false);
    std::printf("labels shifted by %+.0f ms in the test sentences only (models trained unshifted):\n", shift_ms);
    PrintParts(Decompose(session, shifted, train::Evaluate(shifted, unshifted, KeepPredictions())), false);
  }
}

// The realistic actor with one part switched off at a time, simulated into FACECAP_ABLATION_DIR
// (FACECAP_ABLATION_SENTENCES, default 20, × neutral and happy; 6 test sentences each), prepped,
// trained and evaluated against measurement and truth.
TEST(RealisticErrorSources, ActorPartsSwitchedOff) {
  const char* root = std::getenv("FACECAP_ABLATION_DIR");
  if (!root) GTEST_SKIP() << "set FACECAP_ABLATION_DIR to measure";
  const int sentences = static_cast<int>(NumbersFromEnv("FACECAP_ABLATION_SENTENCES", {20}).front());
  using Change = void (*)(sim::SimulationOptions&);
  const auto no_drift = [](sim::SimulationOptions& o) { o.realistic.resting_drift_mm = 0; };
  const auto no_clock = [](sim::SimulationOptions& o) {
    o.realistic.gesture_lead_min_s = o.realistic.gesture_lead_max_s = 0;
    o.realistic.gesture_jitter_s = 0;
  };
  const auto no_aligner_errors = [](sim::SimulationOptions& o) { o.realistic.aligner = sim::AlignerErrorOptions::None(); };
  const auto no_background = [](sim::SimulationOptions& o) { o.realistic.background_scale = 0; };
  const auto no_blinks = [](sim::SimulationOptions& o) {
    o.realistic.blink_rate_hz = 0;
    o.realistic.swallow_probability = 0;
  };
  const auto steady_emotion = [](sim::SimulationOptions& o) {
    o.realistic.weak_probability = 0;
    o.realistic.mix_probability = 0;
    o.realistic.rate_spread = 0;
  };
  const auto no_artefacts = [](sim::SimulationOptions& o) { o.artefacts.enabled = false; };
  const std::vector<std::pair<std::string, std::vector<Change>>> variants{
      {"full", {}},
      {"no-resting-drift", {no_drift}},
      {"no-gesture-clock", {no_clock}},
      {"no-aligner-errors", {no_aligner_errors}},
      {"no-background", {no_background}},
      {"no-blinks-swallows", {no_blinks}},
      {"steady-emotion", {steady_emotion}},
      {"no-artefacts", {no_artefacts}},
      {"all-off", {no_drift, no_clock, no_aligner_errors, no_background, no_blinks, steady_emotion, no_artefacts}}};
  for (const auto& [name, changes] : variants) {
    const fs::path dir = fs::path(root) / name;
    auto options = SmallSession(dir, sentences, {core::Emotion::kNeutral, core::Emotion::kHappy}, 1);
    options.actor_model = sim::ActorModel::kRealistic;
    options.replace = true;
    for (const Change change : changes) change(options);
    sim::Simulate(options);
    prep::PrepOptions prep;
    prep.export_split.test_sentences_per_emotion = 6;
    prep::RunPrep(dir, prep);
    const prep::Corpus corpus = prep::ReadCorpus(dir / "corpus.h5");
    const auto models = train::TrainModels(corpus, {});
    std::printf("\nrealistic actor, %s (%d sentences × neutral, happy; 6 test each):\n", name.c_str(), sentences);
    PrintParts(Decompose(dir, corpus, train::Evaluate(corpus, models, KeepPredictions())), false);
  }
}

}  // namespace
}  // namespace facecap::test
