#include "training/report.h"

#include <cmath>
#include <random>
#include <regex>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <tinyxml2.h>

#include "core/error.h"
#include "tests/test_support.h"

namespace facecap::train {
namespace {

namespace fs = std::filesystem;
constexpr int kFaps = 38;

MethodScores Scores(const std::string& method, double rmse, double lip, std::vector<double> r) {
  MethodScores m;
  m.method = method;
  m.rmse_fapu = rmse;
  m.lip_rmse_mm = lip;
  m.component_correlation = std::move(r);
  m.fap_correlation.assign(kFaps, 0.5);
  return m;
}

std::vector<double> VarianceCurve() {
  std::vector<double> ratio(kFaps);
  double sum = 0.0;
  for (int i = 0; i < kFaps; ++i) sum += ratio[static_cast<std::size_t>(i)] = std::pow(0.6, i);
  for (double& r : ratio) r /= sum;
  return ratio;
}

EmotionEvaluation EmotionEval(const std::string& emotion, double model_rmse, std::mt19937_64& rng) {
  std::normal_distribution<double> noise(0.0, 0.05);
  EmotionEvaluation e;
  e.emotion = emotion;
  e.test_utterances = 4;
  e.test_frames = 1234;
  e.methods = {Scores("cohen-massaro", model_rmse, 0.812, {0.9, 0.8, 0.7}),
               Scores("piecewise-constant", 2.5, 1.9, {0.5, 0.4, 0.3}), Scores("linear", 2.0, 1.5, {0.6, 0.5, 0.4}),
               Scores("neutral-model", 1.8, std::nan(""), {0.7, 0.6, 0.5})};
  const double dynamic[] = {0.777, 0.7, 1.5, 2.222};  // utterance-centred RMSE, in the same order
  for (std::size_t m = 0; m < e.methods.size(); ++m) e.methods[m].dynamic_rmse_fapu = dynamic[m];
  e.explained_variance_ratio = VarianceCurve();
  e.components = 3;
  for (int c = 0; c < 3; ++c) {
    std::vector<IterationRecord> curve;
    for (int it = 0; it <= 15; ++it) {
      const double train = 1.0 / (1 + it) + 0.1 + c * 0.05;
      const double heldout = train + 0.002 * (it - 8) * (it - 8) / 10 + noise(rng) * 0.01;
      curve.push_back(IterationRecord{it, train, heldout});
    }
    e.training_curves.push_back(curve);
    e.best_iterations.push_back(8 + c);
  }
  for (int k = 0; k < 2; ++k) {
    TrajectoryExample ex;
    ex.utterance = emotion + "_s0" + std::to_string(k);
    ex.fps = 60.0;
    ex.fap_ids = {3, 5};
    ex.measured.resize(120, 2);
    for (int t = 0; t < 120; ++t) {
      ex.measured(t, 0) = 100 * std::sin(t / 10.0);
      ex.measured(t, 1) = 50 * std::cos(t / 7.0);
    }
    ex.measured(60, 0) = std::nan("");  // a missing frame must not break the plot
    ex.predicted = ex.measured.array() + 3.0;
    ex.baseline = (ex.measured.array() / 25.0).round() * 25.0;
    e.examples.push_back(ex);
  }
  return e;
}

Model ModelFor(const std::string& emotion) {
  Model m;
  m.emotion = emotion;
  m.fps = 60.0;
  m.pca.mean = Eigen::VectorXd::Zero(kFaps);
  m.pca.components = Eigen::MatrixXd::Zero(3, kFaps);
  const std::vector<double> ratio = VarianceCurve();
  m.pca.explained_variance_ratio = Eigen::Map<const Eigen::VectorXd>(ratio.data(), kFaps);
  m.pca.explained_variance = m.pca.explained_variance_ratio;
  for (int c = 0; c < 3; ++c) {
    ComponentModel cm;
    cm.iterations = 14 + c;
    cm.best_iteration = 8 + c;
    cm.stop_reason = c == 2 ? "max iterations" : "no held-out improvement";
    cm.seconds = 0.5;
    m.components.push_back(cm);
  }
  m.training.train_frames = 45678;
  m.training.train_rmse_fapu = 0.987;
  m.training.validation_rmse_fapu = 1.111;
  m.training.seconds = 12.34;
  return m;
}

Evaluation MakeEvaluation(bool recognition) {
  auto rng = test::Rng(11);
  Evaluation evaluation;
  evaluation.corpus = "demo/session/corpus.h5";
  evaluation.emotions = {EmotionEval("happy", 1.234, rng), EmotionEval("sad", 1.5, rng)};
  if (recognition) {
    RecognitionResult r;
    r.features = "mean+tempo";
    r.features_description = "per utterance: mean, tempo";
    r.timing = "neutral";
    RecognitionCheck all;
    all.name = "all";
    all.emotions = {"happy", "sad"};
    // Recorded: 19 of 20 right in each emotion (95 %); synthesised: 7 of 10 and 8 of 10.
    std::vector<std::string> truth, chosen;
    for (int i = 0; i < 20; ++i) truth.push_back("happy"), chosen.push_back(i < 19 ? "happy" : "sad");
    for (int i = 0; i < 20; ++i) truth.push_back("sad"), chosen.push_back(i < 19 ? "sad" : "happy");
    all.recorded = MakeRecognitionTable(truth, chosen, all.emotions, all.emotions);
    all.recorded_sentences = 20;
    truth.clear(), chosen.clear();
    for (int i = 0; i < 10; ++i) truth.push_back("happy"), chosen.push_back(i < 7 ? "happy" : "sad");
    for (int i = 0; i < 10; ++i) truth.push_back("sad"), chosen.push_back(i < 2 ? "happy" : "sad");
    all.synthesised = MakeRecognitionTable(truth, chosen, all.emotions, all.emotions);
    all.synthesised_sentences = 10;
    all.classifier = "test classifier <lda>";
    r.checks.push_back(all);
    evaluation.recognition = r;
  }
  return evaluation;
}

std::string Base64Decode(const std::string& text) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::string out;
  unsigned buffer = 0;
  int bits = 0;
  for (char c : text) {
    const int v = value(c);
    if (v < 0) break;  // '=' padding
    buffer = (buffer << 6) | static_cast<unsigned>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((buffer >> bits) & 0xFF));
    }
  }
  return out;
}

std::size_t Count(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

TEST(Report, WritesSelfContainedHtmlWithTablesAndPlots) {
  test::TempDir dir;
  const Evaluation evaluation = MakeEvaluation(true);
  WriteReport(evaluation, {ModelFor("happy"), ModelFor("sad")}, dir / "report");
  const fs::path out = dir / "report";
  const std::vector<std::string> pngs{"rmse_by_method.png",  "recognition_confusion.png", "recognition_recorded.png", "happy_training.png",
                                      "happy_variance.png",  "happy_trajectories.png",    "sad_training.png",
                                      "sad_variance.png",    "sad_trajectories.png"};
  for (const std::string& name : pngs) {
    ASSERT_TRUE(fs::exists(out / name)) << name;
    EXPECT_FALSE(cv::imread((out / name).string(), cv::IMREAD_COLOR).empty()) << name;
  }
  const std::string html = test::ReadText(out / "report.html");
  // A copy under the build tree for people to look at (like the GUI tests' screenshots).
  WriteReport(evaluation, {ModelFor("happy"), ModelFor("sad")}, fs::path(FACECAP_BINARY_DIR) / "test-output" / "report");

  // Well-formed (XHTML-compatible) and with no external resources.
  tinyxml2::XMLDocument doc;
  ASSERT_EQ(doc.Parse(html.c_str(), html.size()), tinyxml2::XML_SUCCESS) << doc.ErrorStr();
  ASSERT_NE(doc.FirstChildElement("html"), nullptr);
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);

  // One embedded image per plot, each the same PNG as the file beside the report.
  const std::string prefix = "<img src=\"data:image/png;base64,";
  EXPECT_EQ(Count(html, prefix), pngs.size());
  EXPECT_EQ(Count(html, "<img "), pngs.size());
  std::size_t matched = 0;
  for (std::size_t at = html.find(prefix); at != std::string::npos; at = html.find(prefix, at + 1)) {
    const std::size_t start = at + prefix.size(), end = html.find('"', start);
    const std::string png = Base64Decode(html.substr(start, end - start));
    const std::size_t alt = html.find("alt=\"", end) + 5;
    const std::string file = html.substr(alt, html.find('"', alt) - alt);
    EXPECT_EQ(png, test::ReadText(out / file)) << file;
    ++matched;
  }
  EXPECT_EQ(matched, pngs.size());

  // Summary table: the numbers given, formatted to 3 decimals; NaN lip RMSE as n/a.
  EXPECT_NE(html.find("<td>1.234</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>2.500</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>0.812</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>0.800</td>"), std::string::npos) << "mean component correlation of 0.9, 0.8, 0.7";
  EXPECT_NE(html.find("<td>n/a</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>1234</td>"), std::string::npos);
  // Improvement over the baselines for happy: (2.5 − 1.234)/2.5, (2.0 − 1.234)/2.0, (1.8 − 1.234)/1.8.
  EXPECT_NE(html.find(">+50.6 %</td>"), std::string::npos);
  EXPECT_NE(html.find(">+38.3 %</td>"), std::string::npos);
  EXPECT_NE(html.find(">+31.4 %</td>"), std::string::npos);
  // … and in the dynamic RMSE: (0.7 − 0.777)/0.7 (the model worse), (1.5 − 0.777)/1.5, (2.222 − 0.777)/2.222.
  EXPECT_NE(html.find("<td>0.777</td>"), std::string::npos);
  EXPECT_NE(html.find("<td class=\"worse\">-11.0 %</td>"), std::string::npos);
  EXPECT_NE(html.find(">+48.2 %</td>"), std::string::npos);
  EXPECT_NE(html.find(">+65.0 %</td>"), std::string::npos);
  EXPECT_NE(html.find("vs linear, dynamic</th>"), std::string::npos);
  // Training summary: K, kept variance, iterations 14+15+16, per-component ranges, reasons, time.
  const double kept = 100.0 * ModelFor("happy").pca.KeptVarianceRatio();
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "<td>%.2f</td>", kept);
  EXPECT_NE(html.find(buffer), std::string::npos) << buffer;
  EXPECT_NE(html.find("<td>45</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>14\xE2\x80\x93" "16</td>"), std::string::npos);
  EXPECT_NE(html.find("max iterations \xC3\x97" "1; no held-out improvement \xC3\x97" "2"), std::string::npos);
  EXPECT_NE(html.find("<td>12.34</td>"), std::string::npos);
  // Recognition: counts, row rates with Wilson intervals and p against chance, the paper's human
  // rates, both tables, the escaped classifier text.
  EXPECT_NE(html.find("<td class=\"diag\">7</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>10</td><td>70.0</td><td>39.7\xE2\x80\x93" "89.2</td><td>0.17</td><td>73</td>"), std::string::npos)
      << "happy: 7/10 with its interval beside the human 73 %";
  EXPECT_NE(html.find("<td>10</td><td>80.0</td><td>49.0\xE2\x80\x93" "94.3</td><td>0.055</td><td>40</td>"), std::string::npos)
      << "sad: 8/10 beside the human 40 %";
  EXPECT_NE(html.find("<td>40</td><td>95.0</td>"), std::string::npos) << "recorded overall 38/40";
  EXPECT_EQ(Count(html, "recorded as \xE2\x86\x93"), 1u);
  EXPECT_EQ(Count(html, "synthesised as \xE2\x86\x93"), 1u);
  EXPECT_NE(html.find("test classifier &lt;lda&gt;"), std::string::npos);
  EXPECT_NE(html.find("cannot be 100 % by construction"), std::string::npos);
}

TEST(Report, WithoutRecognitionHasNoConfusionPlot) {
  test::TempDir dir;
  Evaluation evaluation = MakeEvaluation(false);
  evaluation.emotions[1].examples.clear();  // no examples: no trajectory plot for sad
  WriteReport(evaluation, {ModelFor("happy")}, dir.path());
  EXPECT_FALSE(fs::exists(dir / "recognition_confusion.png"));
  EXPECT_FALSE(fs::exists(dir / "recognition_recorded.png"));
  EXPECT_FALSE(fs::exists(dir / "sad_trajectories.png"));
  // The training plot for sad comes from the evaluation, not the (missing) model.
  EXPECT_TRUE(fs::exists(dir / "sad_training.png"));
  const std::string html = test::ReadText(dir / "report.html");
  EXPECT_EQ(Count(html, "<img src=\"data:image/png;base64,"), 6u);
  EXPECT_EQ(html.find("recognisability"), std::string::npos);
  EXPECT_NE(html.find("No model was given for: sad"), std::string::npos);
}

TEST(Report, IsDeterministic) {
  test::TempDir a, b;
  WriteReport(MakeEvaluation(true), {ModelFor("happy"), ModelFor("sad")}, a.path());
  WriteReport(MakeEvaluation(true), {ModelFor("happy"), ModelFor("sad")}, b.path());
  EXPECT_EQ(test::ReadText(a / "report.html"), test::ReadText(b / "report.html"));
}

TEST(Report, BadInputGivesClearErrors) {
  test::TempDir dir;
  try {
    WriteReport(Evaluation{}, {}, dir.path());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no emotions"), std::string::npos) << e.what();
  }
  test::WriteText(dir / "file", "x");
  try {
    WriteReport(MakeEvaluation(false), {}, dir / "file" / "report");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot create the report folder"), std::string::npos) << e.what();
  }
  EXPECT_DOUBLE_EQ(PaperHumanRecognitionPercent("happy"), 73.0);
  EXPECT_DOUBLE_EQ(PaperHumanRecognitionPercent("angry"), 60.0);
  EXPECT_DOUBLE_EQ(PaperHumanRecognitionPercent("sad"), 40.0);
  EXPECT_LT(PaperHumanRecognitionPercent("neutral"), 0.0);
}

}  // namespace
}  // namespace facecap::train
