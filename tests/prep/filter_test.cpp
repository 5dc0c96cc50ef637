// The low-pass stage: the Butterworth design against its closed-form magnitude, filtfilt's zero
// phase and unit pass-band gain, runs filtered separately across gaps, noise reduction on
// simulated data against the noise-free truth, options, and the speed of both prep stages.
#include "prep/filter.h"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/c3d.h"
#include "prep/gap_fill.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using std::numbers::pi;

TEST(Filter, DesignMatchesTheButterworthMagnitude) {
  for (int order = 1; order <= 8; ++order)
    for (double rate : {60.0, 100.0, 250.0})
      for (double cutoff : {2.0, 12.0, 0.4 * rate}) {
        const auto sections = prep::DesignButterworthLowPass(order, cutoff, rate);
        EXPECT_EQ(static_cast<int>(sections.size()), (order + 1) / 2);
        EXPECT_NEAR(std::abs(prep::FrequencyResponse(sections, 0.0, rate)), 1.0, 1e-12);
        EXPECT_NEAR(std::abs(prep::FrequencyResponse(sections, cutoff, rate)), 1 / std::sqrt(2.0), 1e-9)
            << order << " " << rate << " " << cutoff;
        // Bilinear Butterworth: |H|² = 1 / (1 + (tan(πf/fs) / tan(πfc/fs))^2n), so at 2·fc the
        // attenuation is set by the order (≈ 6n dB per octave well below Nyquist).
        for (double f : {0.5 * cutoff, 2 * cutoff, 0.49 * rate}) {
          if (f >= rate / 2) continue;
          const double ratio = std::tan(pi * f / rate) / std::tan(pi * cutoff / rate);
          const double expected = 1 / std::sqrt(1 + std::pow(ratio, 2 * order));
          EXPECT_NEAR(std::abs(prep::FrequencyResponse(sections, f, rate)), expected, 1e-9) << order << " " << f;
        }
      }
  // The default at 60 Hz: 2nd order, 12 Hz. One pass −3 dB at 12 Hz, filtfilt −6 dB; at 24 Hz one
  // pass is 1/√(1 + (tan(0.4π)/tan(0.2π))⁴) ≈ −25.1 dB (steeper than the analog 12 dB/octave: the
  // bilinear transform maps Nyquist to infinity).
  const auto sections = prep::DesignButterworthLowPass(2, 12.0, 60.0);
  const double at_cutoff = std::abs(prep::FrequencyResponse(sections, 12.0, 60.0));
  EXPECT_NEAR(20 * std::log10(at_cutoff * at_cutoff), -6.02, 0.01);
  EXPECT_NEAR(20 * std::log10(std::abs(prep::FrequencyResponse(sections, 24.0, 60.0))), -25.09, 0.01);
  // SciPy's butter(2, 0.4): b = [0.20657, 0.41314, 0.20657], a = [1, −0.36953, 0.19582].
  EXPECT_NEAR(sections[0].b0, 0.206572, 1e-6);
  EXPECT_NEAR(sections[0].a1, -0.369527, 1e-6);
  EXPECT_NEAR(sections[0].a2, 0.195816, 1e-6);
  EXPECT_EQ(prep::FiltFiltPadLength(sections), 9);
  EXPECT_EQ(prep::FiltFiltPadLength(prep::DesignButterworthLowPass(3, 12.0, 60.0)), 12);
}

TEST(Filter, FiltFiltHasZeroPhaseAndUnitPassBandGain) {
  const double rate = 60.0;
  const auto sections = prep::DesignButterworthLowPass(2, 12.0, rate);
  for (double f : {0.5, 1.5, 3.0}) {
    const int n = 1200;
    std::vector<double> x(n);
    const double phase = 0.7;
    for (int i = 0; i < n; ++i) x[i] = 10 * std::sin(2 * pi * f * i / rate + phase);
    const auto y = prep::FiltFilt(sections, x);
    // Least-squares fit of a·sin + b·cos on the middle half (away from the padding's transients).
    double ss = 0, sc = 0, cc = 0, ys = 0, yc = 0;
    for (int i = n / 4; i < 3 * n / 4; ++i) {
      const double w = 2 * pi * f * i / rate + phase, s = std::sin(w), c = std::cos(w);
      ss += s * s, sc += s * c, cc += c * c, ys += y[i] * s, yc += y[i] * c;
    }
    const double det = ss * cc - sc * sc;
    const double a = (ys * cc - yc * sc) / det, b = (yc * ss - ys * sc) / det;
    const double shift_periods = std::atan2(b, a) / (2 * pi);
    const double gain = std::hypot(a, b) / 10;
    EXPECT_LT(std::abs(shift_periods), 1e-6) << f << " Hz";
    EXPECT_NEAR(gain, 1.0, 0.01) << f << " Hz";
    const double one_pass = std::abs(prep::FrequencyResponse(sections, f, rate));
    EXPECT_NEAR(gain, one_pass * one_pass, 1e-6) << f << " Hz";
  }
  // A constant passes unchanged, edges included (the steady-state initial conditions).
  const std::vector<double> flat(50, 3.25);
  for (double v : prep::FiltFilt(sections, flat)) EXPECT_NEAR(v, 3.25, 1e-9);
  // A ramp too, up to an edge transient below 1e-3 mm on a 0.5 mm/frame slope (odd extension continues the slope).
  std::vector<double> ramp(50);
  for (int i = 0; i < 50; ++i) ramp[i] = 0.5 * i;
  const auto filtered_ramp = prep::FiltFilt(sections, ramp);
  for (int i = 0; i < 50; ++i) EXPECT_NEAR(filtered_ramp[i], ramp[i], 1e-3) << i;
}

core::Take OneMarker(int frames, double rate) {
  core::Take take({"M"}, frames, rate);
  for (int f = 0; f < frames; ++f)
    for (int c = 0; c < 3; ++c) take.positions(f, c) = static_cast<float>(20 * std::sin(0.05 * f + c) + (f % 3) * 0.3);
  take.flags.setConstant(core::kMeasured);
  return take;
}

TEST(Filter, RunsEitherSideOfAGapAreFilteredSeparately) {
  prep::PrepTake a;
  a.id = "runs";
  a.lab = OneMarker(200, 60.0);
  for (int f = 100; f < 120; ++f) a.lab.SetMissing(f, 0);
  for (int f = 150; f < 155; ++f) a.lab.SetMissing(f, 0);  // leaves 145..149 too short (5 ≤ 9)
  a.lab.flags(170, 0) |= core::kInvalid;
  prep::PrepTake b = a;
  for (int f = 120; f < 150; ++f) b.lab.positions.row(f).array() += 50.0f;  // change one side only
  const auto summary = prep::RunFilter(a, {}, {});
  prep::RunFilter(b, {}, {});
  EXPECT_EQ(summary.runs_filtered, 4);  // 0–99, 120–149, 155–169, 171–199
  EXPECT_EQ(summary.runs_too_short, 0);
  for (int f = 0; f < 100; ++f) EXPECT_EQ(a.lab.Position(f, 0), b.lab.Position(f, 0)) << f;
  for (int f = 155; f < 200; ++f) EXPECT_EQ(a.lab.Position(f, 0), b.lab.Position(f, 0)) << f;
  for (int f = 100; f < 120; ++f) EXPECT_FALSE(a.lab.IsPresent(f, 0));
  EXPECT_EQ(a.lab.Position(170, 0), OneMarker(200, 60.0).Position(170, 0));  // kInvalid untouched
  EXPECT_NE(a.lab.Position(50, 0), OneMarker(200, 60.0).Position(50, 0));    // filtered

  prep::PrepTake shorty;
  shorty.lab = OneMarker(30, 60.0);
  for (int f = 5; f < 10; ++f) shorty.lab.SetMissing(f, 0);  // 0–4 (5 frames) too short, 10–29 filtered
  const core::Take before = shorty.lab;
  const auto short_summary = prep::RunFilter(shorty, {}, {});
  EXPECT_EQ(short_summary.runs_too_short, 1);
  EXPECT_EQ(short_summary.samples_unfiltered, 5);
  EXPECT_EQ(short_summary.runs_filtered, 1);
  for (int f = 0; f < 5; ++f) EXPECT_EQ(shorty.lab.Position(f, 0), before.Position(f, 0));
}

TEST(Filter, BadOptionsNameTheField) {
  const auto message = [](const prep::FilterOptions& options, double rate) {
    try {
      options.Check(rate);
    } catch (const OptionsError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  prep::FilterOptions o;
  o.order = 0;
  EXPECT_NE(message(o, 0).find("filter.order = 0"), std::string::npos) << message(o, 0);
  o.order = 9;
  EXPECT_NE(message(o, 0).find("order"), std::string::npos);
  o = {};
  o.cutoff_hz = 30;
  EXPECT_NE(message(o, 60).find("filter.cutoff_hz = 30 must be < Nyquist"), std::string::npos) << message(o, 60);
  o.cutoff_hz = -1;
  EXPECT_NE(message(o, 0).find("cutoff_hz"), std::string::npos);
  prep::PrepTake take;
  take.lab = OneMarker(50, 60.0);
  o = {};
  o.cutoff_hz = 31;
  EXPECT_THROW(prep::RunFilter(take, {}, o), OptionsError);
  take.lab.rate_hz = 0;
  EXPECT_THROW(prep::RunFilter(take, {}, {}), Error);
}

// ------------------------------------------------------------------------------------------------
// Simulated data

class FilterSession : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    sim::Simulate(SmallSession(dir_->path() / "session", 3, {core::Emotion::kNeutral, core::Emotion::kAngry}, Seed()));
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path Session() { return dir_->path() / "session"; }
  static std::vector<std::string> Ids() {
    std::vector<std::string> ids;
    for (const auto& entry : fs::directory_iterator(Session() / "takes")) ids.push_back(entry.path().filename().string());
    std::sort(ids.begin(), ids.end());
    return ids;
  }
  // head = noise-free truth + N(0, 0.2 mm) where the lab marker is present; `truth` the truth.
  static prep::PrepTake Load(const std::string& id, std::mt19937_64& rng, Eigen::MatrixXd& truth) {
    prep::PrepTake take;
    take.id = id;
    take.lab = io::ReadC3d(Session() / "takes" / id / "markers.c3d");
    const Csv csv = ReadCsv(Session() / "truth" / id / "markers_head.csv");
    take.head_pose = ReadCsv(Session() / "truth" / id / "head_pose.csv").values.rightCols(12);
    truth.resize(take.lab.frame_count(), 3 * take.lab.marker_count());
    for (int m = 0; m < take.lab.marker_count(); ++m) {
      const auto it = std::find(csv.header.begin(), csv.header.end(), take.lab.marker_names[m] + "_x");
      truth.middleCols(3 * m, 3) = csv.values.middleCols(it - csv.header.begin(), 3);
    }
    core::Take head = take.lab;
    std::normal_distribution<double> noise(0.0, 0.2);
    for (Eigen::Index f = 0; f < head.frame_count(); ++f)
      for (int m = 0; m < head.marker_count(); ++m)
        if (take.lab.IsPresent(f, m))
          for (int c = 0; c < 3; ++c) head.positions(f, 3 * m + c) = static_cast<float>(truth(f, 3 * m + c) + noise(rng));
    take.head = std::move(head);
    return take;
  }
  static TempDir* dir_;
};
TempDir* FilterSession::dir_ = nullptr;

TEST_F(FilterSession, ReducesNoiseAgainstTheTruthAndKeepsTheLabFrameConsistent) {
  std::mt19937_64 rng = Rng(5);
  double raw2 = 0, filtered2 = 0;
  std::int64_t n = 0;
  for (const auto& id : Ids()) {
    Eigen::MatrixXd truth;
    prep::PrepTake take = Load(id, rng, truth);
    const core::Take raw = *take.head;
    const auto summary = prep::RunFilter(take, {}, {});
    EXPECT_TRUE(summary.head_frame);
    EXPECT_GT(summary.lab_samples_updated, 0);
    for (Eigen::Index f = 0; f < raw.frame_count(); ++f)
      for (int m = 0; m < raw.marker_count(); ++m) {
        if (!raw.IsPresent(f, m)) {
          EXPECT_FALSE(take.head->IsPresent(f, m));
          continue;
        }
        for (int c = 0; c < 3; ++c) {
          raw2 += std::pow(raw.positions(f, 3 * m + c) - truth(f, 3 * m + c), 2);
          filtered2 += std::pow(take.head->positions(f, 3 * m + c) - truth(f, 3 * m + c), 2);
          ++n;
        }
        const auto pose = take.head_pose.row(f);
        Eigen::Matrix3d r;
        r << pose(0), pose(1), pose(2), pose(3), pose(4), pose(5), pose(6), pose(7), pose(8);
        const Eigen::Vector3d lab = r * take.head->Position(f, m).cast<double>() + pose.tail<3>().transpose();
        EXPECT_LT((take.lab.Position(f, m).cast<double>() - lab).norm(), 1e-2);
      }
  }
  const double raw_rms = std::sqrt(raw2 / n), filtered_rms = std::sqrt(filtered2 / n);
  std::printf("per-coordinate RMS error vs truth: raw %.3f mm, filtered %.3f mm\n", raw_rms, filtered_rms);
  EXPECT_NEAR(raw_rms, 0.2, 0.01);
  EXPECT_LT(filtered_rms, 0.75 * raw_rms);
}

}  // namespace
}  // namespace facecap::test
