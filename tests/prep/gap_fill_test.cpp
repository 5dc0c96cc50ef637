// Gap filling checked against the simulator's noise-free truth: the simulator's own occlusions and
// gaps cut out of complete stretches at 0.1, 0.5 and 1.0 s, PCHIP against the correlation (PCA)
// method; then the flag contract, the limits, invalid frames and a non-face marker set.
#include "prep/gap_fill.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <random>

#include <Eigen/Geometry>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/c3d.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using prep::GapFillOptions;
using Method = GapFillOptions::Method;
using prep::ToString;

// A take as prep sees it after the head frame stage, built from the truth so this test does not
// depend on that stage: head = truth + N(0, 0.2 mm) where the lab marker is present.
struct TruthTake {
  prep::PrepTake take;
  Eigen::MatrixXd truth;  // frames × 3·markers, head frame, noise-free
};

TruthTake LoadTake(const fs::path& session, const std::string& id, std::mt19937_64& rng) {
  TruthTake out;
  prep::PrepTake& take = out.take;
  take.id = id;
  take.take_dir = session / "takes" / id;
  take.info = core::TakeInfo::Load(take.take_dir / "take.json");
  take.lab = io::ReadC3d(take.take_dir / "markers.c3d");
  const Csv csv = ReadCsv(session / "truth" / id / "markers_head.csv");
  const Eigen::Index frames = take.lab.frame_count();
  EXPECT_EQ(csv.values.rows(), frames);
  out.truth.resize(frames, 3 * take.lab.marker_count());
  for (int m = 0; m < take.lab.marker_count(); ++m) {
    const auto column = std::find(csv.header.begin(), csv.header.end(), take.lab.marker_names[m] + "_x");
    EXPECT_NE(column, csv.header.end()) << take.lab.marker_names[m];
    const auto c = static_cast<Eigen::Index>(column - csv.header.begin());
    out.truth.middleCols(3 * m, 3) = csv.values.middleCols(c, 3);
  }
  const Csv pose = ReadCsv(session / "truth" / id / "head_pose.csv");
  take.head_pose = pose.values.rightCols(12);
  core::Take head = take.lab;
  std::normal_distribution<double> noise(0.0, 0.2);
  for (Eigen::Index f = 0; f < frames; ++f)
    for (int m = 0; m < head.marker_count(); ++m) {
      if (!take.lab.IsPresent(f, m)) continue;
      for (int c = 0; c < 3; ++c) head.positions(f, 3 * m + c) = static_cast<float>(out.truth(f, 3 * m + c) + noise(rng));
    }
  take.head = std::move(head);
  return out;
}

// The session tests run on both actors with the same budgets (issue 18: the realistic actor's
// many more degrees of freedom must not cost the gap filler its accuracy). Each actor's session is
// simulated once, on the first test that asks for it.
class GapFillSession : public ::testing::TestWithParam<sim::ActorModel> {
 protected:
  struct Session {
    TempDir dir;
    std::vector<TruthTake> takes;
  };
  static const Session& Simulated(sim::ActorModel actor) {
    static std::map<sim::ActorModel, std::unique_ptr<Session>> sessions;
    auto& session = sessions[actor];
    if (!session) {
      session = std::make_unique<Session>();
      const fs::path folder = session->dir.path() / "session";
      auto options = SmallSession(folder, 4, {Emotion::kNeutral, Emotion::kHappy, Emotion::kAngry}, Seed());
      options.actor_model = actor;
      sim::Simulate(options);
      std::vector<std::string> ids;
      for (const auto& entry : fs::directory_iterator(folder / "takes")) ids.push_back(entry.path().filename().string());
      std::sort(ids.begin(), ids.end());
      std::mt19937_64 rng = Rng(11);
      for (const auto& id : ids) session->takes.push_back(LoadTake(folder, id, rng));
    }
    return *session;
  }
  const std::vector<TruthTake>& Takes() const { return Simulated(GetParam()).takes; }
};

// Squared 3D error sums over the filled samples, per bucket. RMSE per coordinate (the budget's
// measure) is the root of the mean squared coordinate error; the 3D figure is √3 larger.
struct ErrorSum {
  double sum2 = 0;
  std::int64_t samples = 0;
  void Add(const Eigen::Vector3d& e) {
    sum2 += e.squaredNorm();
    ++samples;
  }
  double Rmse() const { return samples > 0 ? std::sqrt(sum2 / static_cast<double>(samples)) : NAN; }
  double RmseCoord() const { return Rmse() / std::sqrt(3.0); }
};

void AddFilledErrors(const core::Take& head, const Eigen::MatrixXd& truth, int marker, Eigen::Index first,
                     Eigen::Index count, ErrorSum& sum) {
  for (Eigen::Index f = first; f < first + count; ++f) {
    ASSERT_TRUE(head.flags(f, marker) & core::kFilled) << "frame " << f << " marker " << marker;
    sum.Add(head.Position(f, marker).cast<double>() - truth.row(f).segment<3>(3 * marker).transpose());
  }
}

const char* Name(Method method) { return method == Method::kPchip ? "pchip" : method == Method::kCorrelation ? "correlation" : "auto"; }

TEST_P(GapFillSession, CutGapsMeetTheErrorBudgetAndCorrelationBeatsPchipOnLongGaps) {
  const std::vector<std::string> markers = {"UpperLipMid",  "LowerLipMid",   "LipCornerLeft", "LipCornerRight",
                                            "UpperLipLeft", "LowerLipRight", "Chin",          "ChinBoss",
                                            "BrowInnerLeft", "BrowMidRight", "BrowOuterLeft"};
  const std::vector<double> lengths_s = {0.1, 0.5, 1.0};
  const std::vector<Method> methods = {Method::kAuto, Method::kPchip, Method::kCorrelation};
  std::map<std::pair<double, Method>, ErrorSum> table;
  std::mt19937_64 rng = Rng(21);
  int trials = 0;
  for (const TruthTake& source : Takes()) {
    const core::Take& head = *source.take.head;
    const double rate = head.rate_hz;
    for (const auto& name : markers) {
      const int m = head.FindMarker(name);
      ASSERT_GE(m, 0) << name;
      for (double seconds : lengths_s) {
        const auto count = static_cast<Eigen::Index>(std::lround(seconds * rate));
        constexpr Eigen::Index kMargin = 4;  // anchors beyond the cut must be measured
        // Candidate starts: the cut and its margins lie in a stretch where the marker is present.
        std::vector<Eigen::Index> starts;
        for (Eigen::Index s = kMargin; s + count + kMargin <= head.frame_count(); ++s) {
          bool ok = true;
          for (Eigen::Index f = s - kMargin; f < s + count + kMargin && ok; ++f) ok = head.IsPresent(f, m);
          if (ok) starts.push_back(s);
        }
        if (starts.empty()) continue;
        const Eigen::Index start = starts[std::uniform_int_distribution<std::size_t>(0, starts.size() - 1)(rng)];
        ++trials;
        for (Method method : methods) {
          prep::PrepTake take = source.take;
          for (Eigen::Index f = start; f < start + count; ++f) take.head->SetMissing(f, m);
          GapFillOptions options;
          options.method = method;
          prep::RunGapFill(take, {}, options);
          AddFilledErrors(*take.head, source.truth, m, start, count, table[{seconds, method}]);
        }
      }
    }
  }
  EXPECT_GT(trials, 200);
  std::printf("gap length | method      | RMSE per coordinate (mm) | RMSE 3D (mm) | samples\n");
  for (const auto& [key, sum] : table)
    std::printf("%7.1f s  | %-11s | %24.3f | %12.3f | %lld\n", key.first, Name(key.second), sum.RmseCoord(),
                sum.Rmse(), static_cast<long long>(sum.samples));
  EXPECT_LT((table[{0.1, Method::kAuto}].RmseCoord()), 0.3);
  EXPECT_LT((table[{0.5, Method::kAuto}].RmseCoord()), 1.0);
  EXPECT_LT((table[{1.0, Method::kAuto}].RmseCoord()), 2.0);
  // Beyond the brief's budget, in 3D: the correlation fill stays near the noise floor (0.35 mm).
  EXPECT_LT((table[{1.0, Method::kAuto}].Rmse()), 0.6);
  EXPECT_LT((table[{0.5, Method::kCorrelation}].Rmse()), (table[{0.5, Method::kPchip}].Rmse()));
  EXPECT_LT((table[{1.0, Method::kCorrelation}].Rmse()), (table[{1.0, Method::kPchip}].Rmse()));
}

TEST_P(GapFillSession, SimulatorGapsMeetTheErrorBudget) {
  // Buckets by gap length: ≤ 0.1 s, ≤ 0.5 s, ≤ 1.0 s, with the budgets of the cut-gap test.
  std::map<int, ErrorSum> buckets;
  std::int64_t simulated_gaps = 0;
  for (const TruthTake& source : Takes()) {
    prep::PrepTake take = source.take;
    const core::Take before = *take.head;
    const prep::GapFillSummary summary = prep::RunGapFill(take, {}, {});
    EXPECT_TRUE(summary.head_frame);
    const double rate = before.rate_hz;
    for (int m = 0; m < before.marker_count(); ++m)
      for (Eigen::Index f = 0; f < before.frame_count();) {
        if (before.IsPresent(f, m)) {
          ++f;
          continue;
        }
        const Eigen::Index first = f;
        while (f < before.frame_count() && !before.IsPresent(f, m)) ++f;
        const Eigen::Index count = f - first;
        if (first == 0 || f == before.frame_count()) continue;  // edges stay missing (checked elsewhere)
        if (count > static_cast<Eigen::Index>(std::lround(1.0 * rate))) continue;  // beyond max_gap_s
        ++simulated_gaps;
        const double seconds = static_cast<double>(count) / rate;
        const int bucket = seconds <= 0.1 + 1e-9 ? 0 : seconds <= 0.5 + 1e-9 ? 1 : 2;
        AddFilledErrors(*take.head, source.truth, m, first, count, buckets[bucket]);
        // The lab frame got the same samples through the true head pose.
        for (Eigen::Index g = first; g < f; ++g) EXPECT_TRUE(take.lab.flags(g, m) & core::kFilled);
      }
  }
  EXPECT_GT(simulated_gaps, 10);
  const char* labels[] = {"<= 0.1 s", "<= 0.5 s", "<= 1.0 s"};
  const double budgets[] = {0.3, 1.0, 2.0};
  std::printf("simulator gaps | RMSE per coordinate (mm) | RMSE 3D (mm) | samples\n");
  for (const auto& [bucket, sum] : buckets) {
    std::printf("%-14s | %24.3f | %12.3f | %lld\n", labels[bucket], sum.RmseCoord(), sum.Rmse(),
                static_cast<long long>(sum.samples));
    EXPECT_LT(sum.RmseCoord(), budgets[bucket]) << labels[bucket];
  }
}

TEST_P(GapFillSession, LabFramePositionsFollowTheHeadPose) {
  // The take with the most interior gaps.
  prep::PrepTake take;
  core::Take lab_before;
  std::int64_t most = -1;
  for (const TruthTake& source : Takes()) {
    prep::PrepTake candidate = source.take;
    const core::Take lab = candidate.lab;
    const auto summary = prep::RunGapFill(candidate, {}, {});
    if (summary.lab_filled_samples > most) {
      most = summary.lab_filled_samples;
      take = std::move(candidate);
      lab_before = lab;
    }
  }
  ASSERT_GT(most, 0);
  for (Eigen::Index f = 0; f < take.lab.frame_count(); ++f)
    for (int m = 0; m < take.lab.marker_count(); ++m) {
      if (lab_before.IsPresent(f, m) || !take.lab.IsPresent(f, m)) continue;
      const auto pose = take.head_pose.row(f);
      Eigen::Matrix3d r;
      r << pose(0), pose(1), pose(2), pose(3), pose(4), pose(5), pose(6), pose(7), pose(8);
      const Eigen::Vector3d expected = r * take.head->Position(f, m).cast<double>() + pose.tail<3>().transpose();
      EXPECT_LT((take.lab.Position(f, m).cast<double>() - expected).norm(), 1e-2);
      EXPECT_EQ(take.lab.flags(f, m), core::kFilled);
    }
  ASSERT_FALSE(take.info.history.empty());
  EXPECT_EQ(take.info.history.back().name, "gaps");
}

INSTANTIATE_TEST_SUITE_P(Actors, GapFillSession,
                         ::testing::Values(sim::ActorModel::kSimple, sim::ActorModel::kRealistic),
                         [](const auto& actor) { return std::string(sim::ToString(actor.param)); });

// ------------------------------------------------------------------------------------------------
// A non-face marker set: smooth random trajectories, no layout, no head frame.

core::Take SmoothTake(int markers, Eigen::Index frames, double rate, std::mt19937_64& rng) {
  std::vector<std::string> names;
  for (int m = 0; m < markers; ++m) names.push_back("M" + std::to_string(m + 1));
  core::Take take(names, frames, rate);
  std::uniform_real_distribution<double> amp(5, 40), freq(0.1, 0.5), phase(0, 6.28);  // body-like, slow
  for (int m = 0; m < markers; ++m)
    for (int c = 0; c < 3; ++c) {
      const double a1 = amp(rng), f1 = freq(rng), p1 = phase(rng), a2 = amp(rng) / 3, f2 = freq(rng) * 2, p2 = phase(rng);
      for (Eigen::Index f = 0; f < frames; ++f) {
        const double t = static_cast<double>(f) / rate;
        take.positions(f, 3 * m + c) = static_cast<float>(100 * m + a1 * std::sin(6.283 * f1 * t + p1) +
                                                         a2 * std::sin(6.283 * f2 * t + p2));
      }
    }
  take.flags.setConstant(core::kMeasured);
  take.residuals.setConstant(0.5f);
  return take;
}

TEST(GapFill, FlagsLimitsAndInvalidFramesOnANonFaceMarkerSet) {
  std::mt19937_64 rng = Rng(31);
  prep::PrepTake take;
  take.id = "body";
  take.lab = SmoothTake(6, 400, 100.0, rng);
  const core::Take truth = take.lab;
  core::Take& lab = take.lab;
  for (Eigen::Index f = 50; f < 58; ++f) lab.SetMissing(f, 0);      // 0.08 s: PCHIP
  for (Eigen::Index f = 100; f < 150; ++f) lab.SetMissing(f, 1);    // 0.5 s: correlation or fallback
  for (Eigen::Index f = 200; f < 320; ++f) lab.SetMissing(f, 2);    // 1.2 s: longer than max_gap_s
  for (Eigen::Index f = 0; f < 10; ++f) lab.SetMissing(f, 3);       // at the start: no left neighbour
  for (Eigen::Index f = 390; f < 400; ++f) lab.SetMissing(f, 4);    // at the end
  // An invalid frame inside a gap and an invalid present sample: neither may change.
  for (Eigen::Index f = 60; f < 66; ++f) lab.SetMissing(f, 5);
  lab.flags(62, 5) = core::kInvalid;
  lab.flags(80, 5) |= core::kInvalid;
  const Eigen::Vector3f invalid_value = lab.Position(80, 5);

  const prep::GapFillSummary summary = prep::RunGapFill(take, {}, {});
  EXPECT_FALSE(summary.head_frame);
  EXPECT_EQ(summary.gaps, 6);
  EXPECT_EQ(summary.filled_samples, 8 + 50 + 5);
  EXPECT_EQ(summary.left_missing, 120 + 10 + 10);
  EXPECT_EQ(summary.filled_by_pchip + summary.filled_by_correlation, summary.filled_samples);
  EXPECT_NEAR(summary.filled_fraction, 63.0 / (63.0 + 140.0), 1e-12);

  for (Eigen::Index f = 0; f < lab.frame_count(); ++f)
    for (int m = 0; m < lab.marker_count(); ++m) {
      const bool was_cut = (m == 0 && f >= 50 && f < 58) || (m == 1 && f >= 100 && f < 150) ||
                           (m == 5 && f >= 60 && f < 66 && f != 62);
      if (was_cut) {
        EXPECT_EQ(lab.flags(f, m), core::kFilled) << f << "," << m;
        EXPECT_TRUE(lab.IsPresent(f, m));
      } else if ((m == 2 && f >= 200 && f < 320) || (m == 3 && f < 10) || (m == 4 && f >= 390)) {
        EXPECT_FALSE(lab.IsPresent(f, m)) << f << "," << m;
        EXPECT_EQ(lab.flags(f, m), 0);
      }
    }
  EXPECT_FALSE(lab.IsPresent(62, 5));
  EXPECT_EQ(lab.flags(62, 5), core::kInvalid);
  EXPECT_EQ(lab.Position(80, 5), invalid_value);
  EXPECT_TRUE(lab.flags(80, 5) & core::kInvalid);
  // Uncorrelated markers give the correlation fill little to work with; the edge blend still keeps
  // a short fill of slow trajectories within a millimetre of the truth.
  for (Eigen::Index f = 50; f < 58; ++f)
    EXPECT_LT((lab.Position(f, 0) - truth.Position(f, 0)).norm(), 1.0f) << f;
}

TEST(GapFill, MaxGapZeroFillsNothing) {
  std::mt19937_64 rng = Rng(41);
  prep::PrepTake take;
  take.lab = SmoothTake(3, 100, 60.0, rng);
  for (Eigen::Index f = 40; f < 42; ++f) take.lab.SetMissing(f, 1);
  GapFillOptions options;
  options.pchip_max_gap_s = 0;
  options.max_gap_s = 0;
  const auto summary = prep::RunGapFill(take, {}, options);
  EXPECT_EQ(summary.filled_samples, 0);
  EXPECT_EQ(summary.left_missing, 2);
  EXPECT_FALSE(take.lab.IsPresent(40, 1));
}

TEST(GapFill, PchipIsMonotoneAndExactOnLines) {
  const std::vector<double> t = {0, 1, 2, 5, 6, 7}, y = {0, 1, 2, 5, 6, 7};
  const std::vector<double> q = {2.5, 3, 4, 4.9, 8};
  const auto line = prep::Pchip(t, y, q);
  for (std::size_t i = 0; i < q.size(); ++i) EXPECT_NEAR(line[i], q[i], 1e-12);
  // A step: monotone data must give a monotone fill with no overshoot.
  const std::vector<double> ys = {0, 0, 0, 1, 1, 1};
  std::vector<double> dense;
  for (double x = 0; x <= 7; x += 0.05) dense.push_back(x);
  const auto step = prep::Pchip(t, ys, dense);
  for (std::size_t i = 0; i < step.size(); ++i) {
    EXPECT_GE(step[i], -1e-12);
    EXPECT_LE(step[i], 1 + 1e-12);
    if (i > 0) {
      EXPECT_GE(step[i], step[i - 1] - 1e-12);
    }
  }
  EXPECT_EQ(prep::Pchip(std::vector<double>{3}, std::vector<double>{4}, std::vector<double>{0, 9}),
            (std::vector<double>{4, 4}));
}

// Markers on one rigid body (a cluster moving and turning), so every method has what it needs.
core::Take RigidClusterTake(Eigen::Index frames, double rate, std::mt19937_64& rng) {
  core::Take take({"A", "B", "C", "D", "E"}, frames, rate);
  const Eigen::Vector3d local[] = {{0, 0, 0}, {60, 0, 0}, {0, 50, 0}, {0, 0, 40}, {30, 30, 30}};
  std::normal_distribution<double> noise(0.0, 0.1);
  for (Eigen::Index f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f) / rate;
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(0.6 * std::sin(1.1 * t), Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(0.3 * std::sin(0.7 * t + 1), Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    const Eigen::Vector3d origin(300 * std::sin(0.5 * t), 200 * std::cos(0.3 * t), 900 + 50 * std::sin(t));
    for (int m = 0; m < 5; ++m) {
      const Eigen::Vector3d p = r * local[m] + origin;
      for (int c = 0; c < 3; ++c) take.positions(f, 3 * m + c) = static_cast<float>(p(c) + noise(rng));
    }
  }
  take.flags.setConstant(core::kMeasured);
  return take;
}

TEST(GapFill, EveryMethodOnARigidClusterAndOneReportPerGap) {
  std::mt19937_64 rng = Rng(51);
  const core::Take truth = RigidClusterTake(1000, 100.0, rng);
  for (Method method : {Method::kAuto, Method::kPca, Method::kRigid, Method::kPattern, Method::kPchip}) {
    core::Take take = truth;
    for (Eigen::Index f = 400; f < 460; ++f) take.SetMissing(f, 4);   // 0.6 s in the middle
    for (Eigen::Index f = 0; f < 5; ++f) take.SetMissing(f, 1);       // at the start
    for (Eigen::Index f = 600; f < 800; ++f) take.SetMissing(f, 2);   // 2 s: beyond max_gap_s
    GapFillOptions options;
    options.method = method;
    const prep::GapFillSummary summary = prep::FillTakeGaps(take, options, "cluster");
    ASSERT_EQ(summary.reports.size(), 3u) << ToString(method);
    // Reports in marker then frame order: B at the start, C too long, E filled.
    EXPECT_FALSE(summary.reports[0].filled);
    EXPECT_NE(summary.reports[0].reason.find("start"), std::string::npos);
    EXPECT_FALSE(summary.reports[1].filled);
    EXPECT_NE(summary.reports[1].reason.find("max_gap_s"), std::string::npos);
    const prep::GapReport& e = summary.reports[2];
    EXPECT_EQ(e.marker, "E");
    EXPECT_EQ(e.first, 400);
    EXPECT_EQ(e.frames, 60);
    ASSERT_TRUE(e.filled);
    EXPECT_EQ(e.validation_gaps, options.validation_gaps);
    if (method != Method::kAuto) {
      EXPECT_EQ(e.method, ToString(method));
    }
    if (method == Method::kAuto) {
      EXPECT_LE(e.validation_rmse_mm, e.pchip_validation_rmse_mm);
      EXPECT_NE(e.method, "pchip");  // a turning rigid body: the donors know where E went
    }
    double worst = 0;
    for (Eigen::Index f = 400; f < 460; ++f) {
      EXPECT_EQ(take.flags(f, 4), core::kFilled);
      worst = std::max(worst, static_cast<double>((take.Position(f, 4) - truth.Position(f, 4)).norm()));
    }
    // Models of the cluster stay near the noise; PCHIP across 0.6 s of turning does not.
    if (method == Method::kRigid || method == Method::kAuto || method == Method::kPca) {
      EXPECT_LT(worst, 2.0) << ToString(method);
    }
  }
}

// The user's donors (options.donors, the studio's gap manager and --donors) are the ones used:
// rigid by exactly those, pattern by that one, and bad names or too few for rigid are refused.
TEST(GapFill, ChosenDonorsAreTheOnesUsed) {
  std::mt19937_64 rng = Rng(57);
  const core::Take truth = RigidClusterTake(1000, 100.0, rng);
  core::Take cut = truth;
  for (Eigen::Index f = 400; f < 460; ++f) cut.SetMissing(f, 4);  // E, 0.6 s
  const auto fill = [&](Method method, std::vector<std::string> donors, core::Take& take) {
    take = cut;
    GapFillOptions options;
    options.method = method;
    options.donors = std::move(donors);
    const auto summary = prep::FillTakeGaps(take, options, "cluster");
    for (const auto& report : summary.reports)
      if (report.marker == "E") return report;
    ADD_FAILURE() << "no report of E's gap";
    return prep::GapReport{};
  };
  core::Take rigid_take, pattern_take, auto_take;
  // E itself among the donors is skipped; the order given is kept.
  const prep::GapReport rigid = fill(Method::kRigid, {"D", "A", "E", "B"}, rigid_take);
  EXPECT_EQ(rigid.method, "rigid");
  EXPECT_EQ(rigid.detail, "donors D A B");
  EXPECT_TRUE(rigid.reason.empty()) << rigid.reason;
  EXPECT_EQ(rigid.validation_gaps, GapFillOptions{}.validation_gaps);
  EXPECT_TRUE(std::isfinite(rigid.validation_rmse_mm));
  const prep::GapReport pattern = fill(Method::kPattern, {"C"}, pattern_take);
  EXPECT_EQ(pattern.method, "pattern");
  EXPECT_EQ(pattern.detail, "donor C");
  // Auto with one donor: the pattern candidate is that donor's, rigid has too few to compete.
  const prep::GapReport chosen = fill(Method::kAuto, {"C"}, auto_take);
  EXPECT_NE(chosen.method, "rigid");
  if (chosen.method == "pattern") {
    EXPECT_EQ(chosen.detail, "donor C");
  }
  double rigid_worst = 0, pattern_worst = 0;
  for (Eigen::Index f = 400; f < 460; ++f) {
    EXPECT_EQ(rigid_take.flags(f, 4), core::kFilled);
    rigid_worst = std::max(rigid_worst, static_cast<double>((rigid_take.Position(f, 4) - truth.Position(f, 4)).norm()));
    pattern_worst = std::max(pattern_worst, static_cast<double>((pattern_take.Position(f, 4) - truth.Position(f, 4)).norm()));
  }
  EXPECT_LT(rigid_worst, 2.0);      // three markers of the body carry E within the noise
  EXPECT_GT(pattern_worst, rigid_worst);  // one donor cannot follow the turn
  // The donors' values differ from the default ranking's (it chooses by spread, not by name).
  core::Take ranked = cut;
  GapFillOptions ranked_options;
  ranked_options.method = Method::kRigid;
  const auto ranked_summary = prep::FillTakeGaps(ranked, ranked_options, "cluster");
  ASSERT_EQ(ranked_summary.reports.size(), 1u);
  EXPECT_NE(ranked_summary.reports[0].detail, "donors D A B");

  // A chosen donor missing at the gap's edge: PCHIP instead, saying why.
  cut.SetMissing(399, 2);
  const prep::GapReport missing = fill(Method::kPattern, {"C"}, pattern_take);
  EXPECT_EQ(missing.method, "pchip");
  EXPECT_NE(missing.reason.find("chosen donors"), std::string::npos) << missing.reason;

  const auto message = [&](Method method, std::vector<std::string> donors) {
    core::Take take = cut;
    GapFillOptions options;
    options.method = method;
    options.donors = std::move(donors);
    try {
      prep::FillTakeGaps(take, options, "cluster");
    } catch (const OptionsError& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(Method::kRigid, {"A", "B"}).find("gap_fill.donors = A,B must name at least 3"), std::string::npos)
      << message(Method::kRigid, {"A", "B"});
  EXPECT_NE(message(Method::kPattern, {"Nope"}).find("gap_fill.donors = Nope is not a marker of cluster"), std::string::npos)
      << message(Method::kPattern, {"Nope"});
  EXPECT_NE(message(Method::kAuto, {""}).find("gap_fill.donors"), std::string::npos) << message(Method::kAuto, {""});
}

TEST(GapFill, ADroppedFrameInsideAGapKeepsTheModelFill) {
  std::mt19937_64 rng = Rng(61);
  const core::Take truth = RigidClusterTake(800, 100.0, rng);
  core::Take take = truth;
  for (Eigen::Index f = 300; f < 350; ++f) take.SetMissing(f, 0);
  for (int m = 0; m < take.marker_count(); ++m) take.SetMissing(320, m);  // every marker, one sample
  GapFillOptions options;
  options.method = Method::kPca;
  const auto summary = prep::FillTakeGaps(take, options, "dropped");
  ASSERT_FALSE(summary.reports.empty());
  EXPECT_EQ(summary.reports[0].method, "pca");
  EXPECT_TRUE(summary.reports[0].reason.empty()) << summary.reports[0].reason;
  // The other markers' one-sample gaps at the dropped frame have no donor at all: PCHIP, said so.
  EXPECT_EQ(summary.correlation_fallbacks, 4);
  for (std::size_t i = 1; i < summary.reports.size(); ++i)
    EXPECT_NE(summary.reports[i].reason.find("pchip instead"), std::string::npos);
  for (Eigen::Index f = 300; f < 350; ++f)
    EXPECT_LT((take.Position(f, 0) - truth.Position(f, 0)).norm(), 2.0f) << f;
}

TEST(GapFill, OnlyTheMarkersAskedForAndUnknownNamesAreRefused) {
  std::mt19937_64 rng = Rng(71);
  core::Take take = RigidClusterTake(400, 100.0, rng);
  for (Eigen::Index f = 100; f < 120; ++f) {
    take.SetMissing(f, 1);
    take.SetMissing(f, 3);
  }
  GapFillOptions options;
  options.markers = {"D"};
  const auto summary = prep::FillTakeGaps(take, options, "subset");
  EXPECT_EQ(summary.gaps, 1);
  EXPECT_TRUE(take.IsPresent(110, 3));
  EXPECT_FALSE(take.IsPresent(110, 1));
  options.markers = {"Nope"};
  try {
    prep::FillTakeGaps(take, options, "subset");
    ADD_FAILURE() << "unknown marker accepted";
  } catch (const OptionsError& error) {
    EXPECT_NE(std::string(error.what()).find("gap_fill.markers = Nope"), std::string::npos) << error.what();
  }
  EXPECT_EQ(prep::ParseGapFillMethod("rigid"), Method::kRigid);
  EXPECT_THROW(prep::ParseGapFillMethod("spline"), OptionsError);
}

TEST(GapFill, BadOptionsNameTheField) {
  const auto message = [](GapFillOptions options) {
    try {
      options.Check();
    } catch (const OptionsError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  GapFillOptions o;
  o.max_gap_s = -1;
  EXPECT_NE(message(o).find("max_gap_s = -1"), std::string::npos) << message(o);
  o = {};
  o.pchip_max_gap_s = -0.5;
  EXPECT_NE(message(o).find("pchip_max_gap_s"), std::string::npos) << message(o);
  o = {};
  o.pchip_max_gap_s = 2;
  EXPECT_NE(message(o).find("max_gap_s"), std::string::npos) << message(o);
  o = {};
  o.pca_variance = 0;
  EXPECT_NE(message(o).find("pca_variance"), std::string::npos) << message(o);
  o = {};
  o.pca_components = -2;
  EXPECT_NE(message(o).find("pca_components"), std::string::npos) << message(o);
  prep::PrepTake take;
  take.lab = core::Take({"A"}, 10, 60.0);
  o = {};
  o.max_gap_s = -1;
  EXPECT_THROW(prep::RunGapFill(take, {}, o), OptionsError);
  take.lab.rate_hz = 0;
  EXPECT_THROW(prep::RunGapFill(take, {}, {}), Error);
}

}  // namespace
}  // namespace facecap::test
