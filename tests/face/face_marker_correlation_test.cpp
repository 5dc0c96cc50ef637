// A recorded take's FAPs played on the face move the face's feature points as the actor's markers
// moved (issue 15, "What must hold"): a small simulated session (the simple actor) goes through
// prep (identify, marker artefacts, head frame, gaps, filter, FAPs) as the pipeline runs it; each
// take's FAPs are played with FaceDeformer, and at every marker-bearing feature point the face's
// displacement from its neutral is compared with the marker's head-frame displacement from the
// actor's neutral, per coordinate, after scaling the marker's by the ratio of the face's FAPU to the actor's. Both are displacements of the same
// point in the same frame and unit, so the correlation must be high wherever the point moves.
//
// The judging rule (docs/face-model.md, "What holds"): a coordinate moves when the measured
// marker's SD is over 0.5 mm. One a marker FAP reads is judged against the measured marker (the
// FAP carries exactly that, noise included): correlation ≥ 0.95 and slope 1 ± 0.05. One no FAP
// reads is judged against the simulator's noise-free truth (truth/<take>/markers_head.csv; the
// brief: "Accuracy is measured against the simulator's ground truth"), since the face cannot see
// the tracker's noise there: correlation ≥ 0.95 and slope in [0.8, 1.25]. The measured-marker
// correlation stays printed, with its ceiling.
//
// Also here: FAP 48 (head_pitch) and prep's head pitch count the same nod with opposite signs —
// a convention, not an error (docs/face-model.md, "Head"): the test pins the conversion.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include <gtest/gtest.h>

#include "core/emotion.h"
#include "core/mpeg4/fap_table.h"
#include "prep/fap_stage.h"
#include "prep/filter.h"
#include "prep/gap_fill.h"
#include "prep/head_frame.h"
#include "prep/identify.h"
#include "prep/marker_artefacts.h"
#include "prep/pipeline.h"
#include "tests/face/face_test_support.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap::face {
namespace {

namespace fs = std::filesystem;
using core::Emotion;

constexpr double kMinCorrelation = 0.95;
// A coordinate "moves" when its marker displacement's standard deviation is above this (mm):
// well above the tracker noise (0.2 mm), so a correlation there measures motion, not noise.
constexpr double kMovesMm = 0.5;
constexpr double kAngleUnitRad = 1e-5;
// Uncarried coordinates against the truth: the slope the face's point must have (as far as the
// marker, within a quarter).
constexpr double kMinUncarriedSlope = 0.8, kMaxUncarriedSlope = 1.25;

// The marker FAP that reads feature point `fp` along head axis `axis` (nullptr when none does:
// MPEG-4 has no parameter for, e.g., the lip corners' depth or the brows' middles sideways).
const core::FapDefinition* FapAlong(const std::string& fp, int axis) {
  for (const auto& fap : core::MarkerFaps())
    if (fap.feature_point == fp && std::abs(fap.direction[axis]) > 0.5) return &fap;
  return nullptr;
}

// The FAPU a displacement of `fp` along `axis` is measured in: that FAP's unit, else MNS
// (vertical and depth) or MW (sideways).
core::FapUnit UnitOf(const std::string& fp, int axis) {
  if (const auto* fap = FapAlong(fp, axis)) return fap->unit;
  return axis == 0 ? core::FapUnit::kMW : core::FapUnit::kMNS;
}

// Pearson correlation and the least-squares slope of y on x.
struct Fit {
  double correlation = 0.0, slope = 0.0, x_std = 0.0;
  std::int64_t samples = 0;
};
Fit Correlate(const std::vector<double>& x, const std::vector<double>& y) {
  Fit fit;
  const auto n = static_cast<double>(x.size());
  fit.samples = static_cast<std::int64_t>(x.size());
  if (x.size() < 2) return fit;
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) mx += x[i], my += y[i];
  mx /= n, my /= n;
  double sxx = 0, syy = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  fit.x_std = std::sqrt(sxx / n);
  fit.correlation = sxx > 0 && syy > 0 ? sxy / std::sqrt(sxx * syy) : 0.0;
  fit.slope = sxx > 0 ? sxy / sxx : 0.0;
  return fit;
}

TEST(FaceMarkerCorrelation, RecordedFapsMoveTheFeaturePointsAsTheMarkersMoved) {
  test::TempDir dir;
  const fs::path session = dir.path() / "session";
  sim::Simulate(test::SmallSession(session, 2, {Emotion::kHappy, Emotion::kAngry, Emotion::kSad}, test::Seed() + 15));
  const prep::SessionContext context = prep::LoadSessionContext(session);
  ASSERT_TRUE(context.fap_map && context.fapu) << "the simulated session has a face layout with measured FAPU";
  const FaceDeformer& deformer = test::ShippedDeformer();
  const FaceRig& rig = deformer.rig();
  const core::MarkerLayout& layout = context.layout;

  // Marker-bearing feature points that the face has a vertex for.
  struct Point {
    std::string marker, fp;
    int vertex = -1;
    Eigen::Vector3d neutral_mm;
    double scale[3];  // face FAPU / actor FAPU per axis
    // The marker's measured and noise-free (truth/<take>/markers_head.csv) displacement, the face's.
    std::vector<double> marker_mm[3], face_mm[3], truth_mm[3];
  };
  std::vector<Point> points;
  for (const auto& m : layout.markers) {
    if (m.role != core::MarkerRole::kFacial || m.feature_point.empty() || !m.neutral_mm) continue;
    const int vertex = rig.FeaturePointVertex(m.feature_point);
    if (vertex < 0) continue;
    Point p{m.name, m.feature_point, vertex, *m.neutral_mm, {}, {}, {}, {}};
    for (int a = 0; a < 3; ++a) {
      const core::FapUnit unit = UnitOf(m.feature_point, a);
      p.scale[a] = rig.fapu.UnitMm(unit) / context.fapu->UnitMm(unit);
    }
    points.push_back(std::move(p));
  }
  ASSERT_GE(points.size(), 20u) << "paper29's facial markers sit on feature points the face has";

  const std::vector<int> ids = core::MarkerFapIds();
  std::vector<std::string> take_ids;
  for (const auto& entry : fs::directory_iterator(session / "takes")) take_ids.push_back(entry.path().filename().string());
  std::sort(take_ids.begin(), take_ids.end());
  ASSERT_EQ(take_ids.size(), 6u);
  Eigen::Matrix3Xf vertices;
  for (const auto& id : take_ids) {
    // The per-take stages of the pipeline, in its order (sync and labels do not touch markers).
    prep::PrepTake take = prep::LoadPrepTake(context, id, /*unlabelled=*/false);
    prep::RunIdentify(take, context, {});
    prep::RunMarkerArtefacts(take, context, {});
    prep::RunHeadFrame(take, context, {});
    prep::RunGapFill(take, context, {});
    prep::RunFilter(take, context, {});  // 12 Hz at the 60 Hz capture, as prep filters it
    prep::RunFaps(take, context, {});
    const core::Take& head = *take.head;
    const test::Csv truth = test::ReadCsv(session / "truth" / id / "markers_head.csv");
    auto truth_column = [&](const std::string& marker, int axis) {
      const auto it = std::find(truth.header.begin(), truth.header.end(), marker + "_" + "xyz"[axis]);
      return it == truth.header.end() ? Eigen::Index{-1} : static_cast<Eigen::Index>(it - truth.header.begin());
    };
    for (Eigen::Index f = 0; f < take.faps.rows(); ++f) {
      if (!take.faps.row(f).allFinite()) continue;
      FapValues faps = FapValues::Zero();
      for (std::size_t k = 0; k < ids.size(); ++k) faps[ids[k] - 1] = take.faps(f, static_cast<Eigen::Index>(k));
      deformer.Deform(faps, vertices);
      for (Point& p : points) {
        const int m = head.FindMarker(p.marker);
        if (m < 0 || !head.IsPresent(f, m)) continue;
        const Eigen::Vector3d marker = head.Position(f, m).cast<double>() - p.neutral_mm;
        const Eigen::Vector3d face = (vertices.col(p.vertex) - deformer.neutral().col(p.vertex)).cast<double>();
        for (int a = 0; a < 3; ++a) {
          p.marker_mm[a].push_back(marker[a] * p.scale[a]);
          p.face_mm[a].push_back(face[a]);
          p.truth_mm[a].push_back((truth.values(f, truth_column(p.marker, a)) - p.neutral_mm[a]) * p.scale[a]);
        }
      }
    }
  }

  // Two kinds of moving coordinate. One a FAP reads (its feature point, its direction): the FAP
  // carries the marker's motion to the face's point, which must follow it (correlation ≥ 0.95,
  // and as far: slope 1 within 5 %). One no FAP reads — the lip corners' and lips' depth, the
  // outer-lip points and middle brows sideways, the cheeks' height, the jaw line: MPEG-4 has no
  // parameter for it, so the marker's motion there is lost in the FAPs and the face's point moves
  // only as the rig's anatomy carries it (weight maps, the corners' depth, lips held at the
  // corners, the driven points' rules for the cheeks' height and the lip sides sideways). Those are
  // judged against the noise-free truth (header comment).
  const char* axis_name = "xyz";
  int carried = 0, uncarried = 0;
  double worst_carried = 1.0, worst_uncarried = 1.0;
  std::printf("%-16s %-5s %4s %9s %11s %8s %8s %8s %10s %10s  %s\n", "marker", "fp", "axis", "samples", "marker std", "corr",
              "slope", "ceiling", "truth corr", "truth slope", "FAP reading it");
  for (const Point& p : points)
    for (int a = 0; a < 3; ++a) {
      const Fit fit = Correlate(p.marker_mm[a], p.face_mm[a]);
      // What the tracker's noise leaves: no face that does not see this marker's own noise (no FAP
      // reads it) can correlate with it better than the marker's truth does.
      const Fit ceiling = Correlate(p.marker_mm[a], p.truth_mm[a]);
      const Fit true_fit = Correlate(p.truth_mm[a], p.face_mm[a]);
      const bool moves = fit.x_std > kMovesMm;
      const core::FapDefinition* fap = FapAlong(p.fp, a);
      std::printf("%-16s %-5s %4c %9lld %8.2f mm %8.4f %8.3f %8.4f %10.4f %10.3f  %s%s\n", p.marker.c_str(), p.fp.c_str(),
                  axis_name[a], static_cast<long long>(fit.samples), fit.x_std, fit.correlation, fit.slope, ceiling.correlation,
                  true_fit.correlation, true_fit.slope,
                  fap ? (std::to_string(fap->id) + " " + std::string(fap->name)).c_str() : "none",
                  moves ? "" : "  (still)");
      if (!moves) continue;
      EXPECT_GT(fit.samples, 500) << p.marker << " " << axis_name[a];
      if (fap) {
        ++carried;
        worst_carried = std::min(worst_carried, fit.correlation);
        EXPECT_GE(fit.correlation, kMinCorrelation) << p.marker << " (" << p.fp << ") " << axis_name[a];
        EXPECT_NEAR(fit.slope, 1.0, 0.05) << p.marker << " " << axis_name[a];
      } else {
        ++uncarried;
        worst_uncarried = std::min(worst_uncarried, true_fit.correlation);
        const std::string where = p.marker + " (" + p.fp + ") " + axis_name[a];
        EXPECT_GT(fit.correlation, 0.0) << where;
        EXPECT_GE(true_fit.correlation, kMinCorrelation) << where << " against the simulator's truth";
        EXPECT_GE(true_fit.slope, kMinUncarriedSlope) << where;
        EXPECT_LE(true_fit.slope, kMaxUncarriedSlope) << where;
        // A point a push FAP carries as one body with its own (rig plateau_to: the outer lip
        // midpoints, which the marker map reads for 2.2 / 2.3) moves in depth as far as the marker.
        for (const RigFap& rig_fap : rig.faps)
          if (a == 2 && rig_fap.plateau_to == p.fp) {
            EXPECT_GE(fit.correlation, kMinCorrelation) << p.marker << " z";
            EXPECT_NEAR(fit.slope, 1.0, 0.05) << p.marker << " z";
          }
      }
    }
  std::printf("%d moving coordinates a FAP reads: lowest correlation %.4f (must be >= %.2f); %d moving coordinates no FAP "
              "reads: lowest correlation against the truth %.4f (must be >= %.2f)\n",
              carried, worst_carried, kMinCorrelation, uncarried, worst_uncarried, kMinCorrelation);
  EXPECT_GE(carried, 18) << "the lips, jaw, brows and cheeks move in speech";
}

// prep's head angles: R = Ry(yaw)·Rx(−pitch)·Rz(roll), pitch positive nose up (the simulator's
// convention). FAP 48–50: R = Ry(49)·Rx(48)·Rz(50), the MPEG-4 table's signs (48 positive nose
// down). So the same head pose is FAP 48 = −pitch, 49 = yaw, 50 = roll (in AU): checked on the
// face's vertices, which the head FAPs turn about the rig's pivot.
TEST(FaceMarkerCorrelation, HeadPitchFapIsMinusPrepPitch) {
  const FaceDeformer& deformer = test::ShippedDeformer();
  ASSERT_TRUE(deformer.Supports(48) && deformer.Supports(49) && deformer.Supports(50));
  const Eigen::Vector3f pivot = deformer.rig().head_pivot_mm.cast<float>();
  const double yaw = 0.11, pitch = 0.17, roll = -0.07;  // rad; pitch > 0: nose up in prep's terms
  FapValues faps = FapValues::Zero();
  faps[47] = -pitch / kAngleUnitRad;
  faps[48] = yaw / kAngleUnitRad;
  faps[49] = roll / kAngleUnitRad;
  const Eigen::Matrix3Xf turned = deformer.Deform(faps);
  const Eigen::Matrix3f r = prep::RotationFromHeadAngles(yaw, pitch, roll).cast<float>();
  const Eigen::Matrix3Xf expected = (r * (deformer.neutral().colwise() - pivot)).colwise() + pivot;
  EXPECT_LT((turned - expected).cwiseAbs().maxCoeff(), 1e-3f) << "mm";
  // And the sign: FAP 48 > 0 takes the nose tip (9.3) down, prep's pitch > 0 up.
  const int nose = deformer.rig().FeaturePointVertex("9.3");
  ASSERT_GE(nose, 0);
  EXPECT_GT(deformer.neutral()(1, nose) - deformer.Deform(test::OneFap(48, 10000))(1, nose), 1.0f);
  const Eigen::Vector3f nose_up = r * (deformer.neutral().col(nose) - pivot) + pivot;
  EXPECT_GT(nose_up.y(), deformer.neutral()(1, nose));
}

}  // namespace
}  // namespace facecap::face
