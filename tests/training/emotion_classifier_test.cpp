#include "training/emotion_classifier.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "tests/test_support.h"

namespace facecap::train {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Samples {
  std::vector<Eigen::VectorXd> features;
  std::vector<std::string> labels, groups;
};

// `sentences` groups, each spoken `takes` times in every class. Class k's mean is `separation`
// standard deviations along feature k (0 = identical distributions); features have very
// different scales, as FAP statistics do.
Samples Synthetic(std::mt19937& rng, const std::vector<std::string>& classes, int sentences, int takes, int dims,
                  double separation) {
  std::normal_distribution<double> noise(0.0, 1.0);
  Samples s;
  for (int sentence = 0; sentence < sentences; ++sentence) {
    for (std::size_t k = 0; k < classes.size(); ++k) {
      for (int t = 0; t < takes; ++t) {
        Eigen::VectorXd x(dims);
        for (int j = 0; j < dims; ++j) {
          const double scale = std::pow(10.0, j % 4 - 1);  // 0.1 … 100
          x[j] = scale * (noise(rng) + (j == static_cast<int>(k) ? separation : 0.0)) + 3.0 * j;
        }
        s.features.push_back(x);
        s.labels.push_back(classes[k]);
        s.groups.push_back("s" + std::to_string(sentence));
      }
    }
  }
  return s;
}

std::mt19937 Rng(std::uint64_t salt) { return std::mt19937(static_cast<std::uint32_t>(test::Rng(salt)())); }

TEST(EmotionFeatures, StatisticsSkipMissingFrames) {
  Eigen::MatrixXd faps(6, 2);
  faps << 0, 2,       //
      1, 2,           //
      kNaN, kNaN,     // a missing frame
      3, 2,           //
      5, kNaN,        // one FAP missing
      kNaN, 2;
  const Eigen::VectorXd f = EmotionFeatures(faps, 60.0);
  ASSERT_EQ(f.size(), 6);
  // Column 0: finite 0, 1, 3, 5; consecutive pairs (0,1) and (3,5).
  EXPECT_DOUBLE_EQ(f[0], 9.0 / 4);
  const double m = 9.0 / 4;
  EXPECT_NEAR(f[2], std::sqrt(((0 - m) * (0 - m) + (1 - m) * (1 - m) + (3 - m) * (3 - m) + (5 - m) * (5 - m)) / 4), 1e-12);
  EXPECT_DOUBLE_EQ(f[4], (1.0 + 2.0) / 2 * 60.0);
  // Column 1: constant, its pair (0,1) only.
  EXPECT_DOUBLE_EQ(f[1], 2.0);
  EXPECT_DOUBLE_EQ(f[3], 0.0);
  EXPECT_DOUBLE_EQ(f[5], 0.0);
}

TEST(EmotionFeatures, VelocityScalesWithFrameRate) {
  Eigen::MatrixXd faps(50, 3);
  auto rng = Rng(2);
  std::normal_distribution<double> n;
  for (Eigen::Index i = 0; i < faps.size(); ++i) faps.data()[i] = n(rng);
  const Eigen::VectorXd a = EmotionFeatures(faps, 60.0), b = EmotionFeatures(faps, 120.0);
  EXPECT_EQ(a.head(6), b.head(6));
  EXPECT_NEAR((b.tail(3) - 2.0 * a.tail(3)).norm(), 0.0, 1e-12);
}

TEST(EmotionFeatures, BadInputGivesClearErrors) {
  Eigen::MatrixXd faps = Eigen::MatrixXd::Zero(10, 2);
  try {
    EmotionFeatures(faps, 0.0);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("fps"), std::string::npos) << e.what();
  }
  faps.col(1).setConstant(kNaN);
  faps(4, 1) = 1.0;  // one finite frame: no velocity
  try {
    EmotionFeatures(faps, 60.0);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("FAP column 1 has 1 finite frames"), std::string::npos) << e.what();
  }
  EXPECT_THROW(EmotionFeatures(Eigen::MatrixXd(10, 0), 60.0), Error);
}

TEST(EmotionClassifier, SeparableClassesAreRecoveredPerfectly) {
  auto rng = Rng(3);
  const std::vector<std::string> classes{"angry", "happy", "neutral", "sad"};
  const Samples s = Synthetic(rng, classes, 8, 2, 20, 8.0);
  EmotionClassifier classifier;
  EXPECT_DOUBLE_EQ(classifier.LeaveOneGroupOutAccuracy(s.features, s.labels, s.groups), 1.0);
  const std::vector<std::string> predicted = classifier.LeaveOneGroupOutPredictions(s.features, s.labels, s.groups);
  const Eigen::MatrixXi confusion = ConfusionMatrix(s.labels, predicted, classes);
  EXPECT_EQ(confusion, Eigen::MatrixXi::Identity(4, 4) * 16);

  classifier.Fit(s.features, s.labels);
  EXPECT_EQ(classifier.classes(), classes);
  EXPECT_GE(classifier.shrinkage(), 0.0);
  EXPECT_LE(classifier.shrinkage(), 1.0);
  // New samples of each class.
  auto fresh_rng = Rng(4);
  const Samples fresh = Synthetic(fresh_rng, classes, 3, 1, 20, 8.0);
  for (std::size_t i = 0; i < fresh.features.size(); ++i) EXPECT_EQ(classifier.Predict(fresh.features[i]), fresh.labels[i]);
  EXPECT_NE(classifier.Description().find("Ledoit-Wolf"), std::string::npos);
}

TEST(EmotionClassifier, IdenticalDistributionsGiveChance) {
  auto rng = Rng(5);
  const std::vector<std::string> classes{"happy", "sad"};
  const Samples s = Synthetic(rng, classes, 50, 4, 12, 0.0);  // 400 samples
  const double accuracy = EmotionClassifier().LeaveOneGroupOutAccuracy(s.features, s.labels, s.groups);
  // Binomial sd at chance is 0.025; leave-one-out with class means is biased slightly below chance.
  EXPECT_NEAR(accuracy, 0.5, 0.12);
}

TEST(EmotionClassifier, WeakSeparationIsBetweenChanceAndPerfect) {
  auto rng = Rng(6);
  const std::vector<std::string> classes{"angry", "happy", "sad"};
  const Samples s = Synthetic(rng, classes, 30, 2, 10, 1.0);
  const double accuracy = EmotionClassifier().LeaveOneGroupOutAccuracy(s.features, s.labels, s.groups);
  EXPECT_GT(accuracy, 0.45);  // chance is 1/3
  EXPECT_LT(accuracy, 0.9);
}

TEST(EmotionClassifier, StandardisationMakesFeatureScaleIrrelevant) {
  auto rng = Rng(7);
  const std::vector<std::string> classes{"a", "b", "c"};
  Samples s = Synthetic(rng, classes, 10, 1, 8, 1.5);
  EmotionClassifier plain(ClassifierOptions{0.3});
  plain.Fit(s.features, s.labels);
  Samples scaled = s;
  for (auto& x : scaled.features) x[2] *= 1e4, x[5] = x[5] * 1e-3 + 7.0;
  EmotionClassifier rescaled(ClassifierOptions{0.3});
  rescaled.Fit(scaled.features, scaled.labels);
  for (std::size_t i = 0; i < s.features.size(); ++i) {
    EXPECT_EQ(plain.Predict(s.features[i]), rescaled.Predict(scaled.features[i]));
    EXPECT_NEAR((plain.Scores(s.features[i]) - rescaled.Scores(scaled.features[i])).norm(), 0.0, 1e-7);
  }
}

TEST(EmotionClassifier, IsDeterministicAndShrinksWhenSamplesAreFew) {
  auto rng = Rng(8);
  const std::vector<std::string> classes{"a", "b"};
  // 1000 samples of 5 strongly correlated features (a common factor): the covariance is far from
  // a scaled identity and well estimated, so Ledoit–Wolf shrinks little.
  Samples many;
  std::normal_distribution<double> n;
  for (int i = 0; i < 1000; ++i) {
    const double factor = n(rng);
    Eigen::VectorXd x(5);
    for (int j = 0; j < 5; ++j) x[j] = factor + 0.3 * n(rng) + (i % 2 == 0 && j == 0 ? 0.5 : 0.0);
    many.features.push_back(x);
    many.labels.push_back(i % 2 == 0 ? "a" : "b");
  }
  EmotionClassifier a, b;
  a.Fit(many.features, many.labels);
  b.Fit(many.features, many.labels);
  EXPECT_EQ(a.Scores(many.features[3]), b.Scores(many.features[3]));
  EXPECT_LT(a.shrinkage(), 0.05) << "1000 samples of 5 correlated features need little shrinkage";
  const Samples few = Synthetic(rng, classes, 5, 1, 60, 1.0);
  EmotionClassifier c;
  c.Fit(few.features, few.labels);
  EXPECT_GT(c.shrinkage(), 0.3) << "10 samples of 60 features need strong shrinkage";
  EmotionClassifier unshrunk(ClassifierOptions{0.0});
  try {
    unshrunk.Fit(few.features, few.labels);
    FAIL() << "a rank-deficient covariance must be refused without shrinkage";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("singular"), std::string::npos) << e.what();
  }
}

TEST(EmotionClassifier, BadInputGivesClearErrors) {
  const Eigen::VectorXd x = Eigen::VectorXd::Ones(3), y = Eigen::VectorXd::Zero(3);
  EmotionClassifier classifier;
  auto message = [&](auto&& call) {
    try {
      call();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([&] { classifier.Fit({}, {}); }).find("no training samples"), std::string::npos);
  EXPECT_NE(message([&] { classifier.Fit({x, y}, {"a"}); }).find("labels has 1 entries but features has 2"),
            std::string::npos);
  EXPECT_NE(message([&] { classifier.Fit({x, y}, {"a", "a"}); }).find("at least 2 classes"), std::string::npos);
  EXPECT_NE(message([&] { classifier.Fit({x, Eigen::VectorXd::Ones(4)}, {"a", "b"}); })
                .find("sample 1 has 4 features but sample 0 has 3"),
            std::string::npos);
  Eigen::VectorXd bad = x;
  bad[1] = kNaN;
  EXPECT_NE(message([&] { classifier.Fit({x, bad}, {"a", "b"}); }).find("sample 1 has non-finite"), std::string::npos);
  EXPECT_NE(message([&] { classifier.Fit({x, y}, {"a", ""}); }).find("empty label"), std::string::npos);
  EXPECT_NE(message([&] { (void)classifier.Predict(x); }).find("before Fit"), std::string::npos);
  classifier.Fit({x, y}, {"a", "b"});
  EXPECT_EQ(classifier.Predict(Eigen::VectorXd::Constant(3, 0.9)), "a");
  EXPECT_EQ(classifier.Predict(Eigen::VectorXd::Constant(3, 0.1)), "b");
  EXPECT_NE(message([&] { (void)classifier.Predict(Eigen::VectorXd::Ones(2)); }).find("has 2 features but the model 3"),
            std::string::npos);
  EXPECT_NE(message([&] { (void)classifier.LeaveOneGroupOutAccuracy({x, y}, {"a", "b"}, {"s1", "s1"}); })
                .find("at least 2 groups"),
            std::string::npos);
  EXPECT_NE(message([&] { (void)classifier.LeaveOneGroupOutAccuracy({x, y, x}, {"a", "b", "a"}, {"s1", "s2"}); })
                .find("groups has 2 entries"),
            std::string::npos);
  // Without s2 only class "a" is left to train on (the other folds are fine).
  EXPECT_NE(message([&] {
              (void)classifier.LeaveOneGroupOutAccuracy({x, y, x, y}, {"a", "b", "a", "a"}, {"s1", "s2", "s2", "s3"});
            })
                .find("without group 's2'"),
            std::string::npos);
  try {
    EmotionClassifier invalid(ClassifierOptions{1.5});
    FAIL();
  } catch (const OptionsError& e) {
    EXPECT_STREQ(e.what(), "ClassifierOptions.shrinkage = 1.5 must be in [0, 1]");
  }
}

TEST(ConfusionMatrix, CountsAndErrors) {
  const std::vector<std::string> classes{"happy", "sad", "angry"};
  const Eigen::MatrixXi m =
      ConfusionMatrix({"happy", "happy", "sad", "angry", "angry"}, {"happy", "sad", "sad", "happy", "angry"}, classes);
  Eigen::MatrixXi expected(3, 3);
  expected << 1, 1, 0, 0, 1, 0, 1, 0, 1;
  EXPECT_EQ(m, expected);
  EXPECT_THROW(ConfusionMatrix({"happy"}, {}, classes), Error);
  try {
    ConfusionMatrix({"happy"}, {"afraid"}, classes);
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "confusion matrix: predicted label 'afraid' is not one of the 3 classes");
  }
  EXPECT_THROW(ConfusionMatrix({}, {}, {"a", "a"}), Error);
}

}  // namespace
}  // namespace facecap::train
