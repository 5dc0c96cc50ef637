// FAP deformation of the shipped face: each FAP alone moves its feature point by value × FAPU
// along its MPEG-4 direction and leaves every other FAP's feature point in place (independence);
// rotations turn what they should by the angle asked; what the face does not support is ignored.
#include <cmath>
#include <set>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/mpeg4/fap_table.h"
#include "tests/face/face_test_support.h"

namespace facecap::face {
namespace {

using test::OneFap;
using test::ShippedDeformer;
using test::ShippedFace;

constexpr double kTolerance = 0.02;  // the 2 %

bool FollowsJaw(const FaceRig& rig, int vertex) {
  for (const auto& id : rig.jaw.followers)
    if (rig.FeaturePointVertex(id) == vertex) return true;
  return false;
}

// The outward unit normal of the skin at `vertex` (area-weighted over its skin triangles).
Eigen::Vector3d SkinNormal(const FaceMesh& mesh, int vertex) {
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  for (int t = 0; t < mesh.triangle_count(); ++t) {
    const auto& tri = mesh.triangles[static_cast<std::size_t>(t)];
    if (mesh.parts[static_cast<std::size_t>(t)] != FacePart::kSkin || (tri[0] != vertex && tri[1] != vertex && tri[2] != vertex)) continue;
    const Eigen::Vector3d& a = mesh.vertices[static_cast<std::size_t>(tri[0])];
    normal += (mesh.vertices[static_cast<std::size_t>(tri[1])] - a).cross(mesh.vertices[static_cast<std::size_t>(tri[2])] - a);
  }
  return normal.normalized();
}

// The translational FAPs (skin and jaw) the face supports.
std::vector<int> TranslationalFaps() {
  std::vector<int> ids;
  for (const RigFap& fap : ShippedFace().rig.faps)
    if (fap.kind == FapKind::kSkin || fap.kind == FapKind::kJaw) ids.push_back(fap.id);
  return ids;
}

TEST(FaceDeformer, SupportsTheFapsTheRigListsAndNoOthers) {
  const FaceDeformer& deformer = ShippedDeformer();
  const std::vector<int> supported = deformer.SupportedFaps();
  EXPECT_EQ(supported.size(), 55u);
  for (int id : {1, 2, 29, 30, 43, 44, 45, 46, 47, 65, 66, 67, 68}) EXPECT_FALSE(deformer.Supports(id)) << id;
  for (int id : {3, 4, 18, 19, 22, 23, 28, 31, 42, 48, 50, 51, 60, 61, 64}) EXPECT_TRUE(deformer.Supports(id)) << id;
  // Every one of the 38 marker FAPs is among them.
  for (int id : core::MarkerFapIds()) EXPECT_TRUE(deformer.Supports(id)) << id;
}

TEST(FaceDeformer, NeutralFramesLeaveTheFaceAsItIs) {
  const FaceDeformer& deformer = ShippedDeformer();
  EXPECT_EQ(deformer.Deform(FapValues::Zero()), deformer.neutral());
  // Unsupported FAPs, NaN and a closing (negative) open_jaw count as neutral.
  FapValues ignored = FapValues::Zero();
  for (int id : {1, 2, 29, 43, 47, 65, 68}) ignored[id - 1] = 500.0;
  ignored[31 - 1] = std::numeric_limits<double>::quiet_NaN();
  ignored[3 - 1] = -300.0;
  EXPECT_EQ(deformer.Deform(ignored), deformer.neutral());
}

// Each translational FAP alone at ±1000 FAPU (open_jaw and the other unidirectional jaw FAP
// 14 both ways, since synthesis produces negative thrust).
TEST(FaceDeformer, EachFapMovesItsFeaturePointByItsValueAndNoOtherFeaturePoint) {
  const FaceDeformer& deformer = ShippedDeformer();
  const FaceRig& rig = ShippedFace().rig;
  const int chin = rig.FeaturePointVertex("2.1");
  int checked_pairs = 0;
  for (int id : TranslationalFaps()) {
    const core::FapDefinition& definition = *core::FindFap(id);
    for (double value : {1000.0, -1000.0}) {
      if (id == 3 && value < 0) continue;  // open_jaw below 0 is neutral (tested above)
      SCOPED_TRACE("FAP " + std::to_string(id) + " " + std::string(definition.name) + " at " + std::to_string(value));
      const Eigen::Matrix3Xf moved = deformer.Deform(OneFap(id, value));
      auto displacement = [&](int v) { return (moved.col(v) - deformer.neutral().col(v)).cast<double>().eval(); };
      const int own = deformer.FeatureVertex(id);
      const double expected_mm = value * rig.fapu.UnitMm(definition.unit);
      const Eigen::Vector3d own_move = displacement(own);
      EXPECT_NEAR(definition.direction.dot(own_move), expected_mm, kTolerance * std::abs(expected_mm));
      // Nothing sideways of the direction either (the rotations' arcs are corrected too) — but
      // skin that slides over bone (face_slide.h) takes the depth that keeps it on the surface:
      // then nothing sideways but depth, and the move lies in the skin's tangent plane.
      const Eigen::Vector3d across = own_move - definition.direction.dot(own_move) * definition.direction;
      if (rig.FindFap(id)->slides) {
        EXPECT_LT(across.head<2>().norm(), kTolerance * std::abs(expected_mm));
        const Eigen::Vector3d normal = SkinNormal(ShippedFace().mesh, own);
        const double slope = std::min(std::abs(definition.direction.dot(normal)) / normal.z(), rig.skinning.slide_max_slope);
        EXPECT_NEAR(std::abs(across.z()), slope * std::abs(expected_mm), kTolerance * std::abs(expected_mm));
        if (slope < rig.skinning.slide_max_slope) {
          EXPECT_LT(std::abs(own_move.dot(normal)), kTolerance * std::abs(expected_mm));
        }
      } else if (const double depth_per_mm = rig.FindFap(id)->depth_per_mm; depth_per_mm != 0.0) {
        // One slope for the whole map (the lip corners): depth per mm along the head axis.
        const int axis = std::abs(definition.direction.x()) > 0.5 ? 0 : 1;
        EXPECT_LT(across.head<2>().norm(), kTolerance * std::abs(expected_mm));
        EXPECT_NEAR(across.z(), depth_per_mm * definition.direction[axis] * expected_mm, kTolerance * std::abs(expected_mm));
      } else {
        EXPECT_LT(across.norm(), kTolerance * std::abs(expected_mm));
      }
      const FapValues measured = deformer.Measure(moved);
      EXPECT_NEAR(measured[id - 1], value, kTolerance * std::abs(value));
      // The jaw carries the lower lip: its feature points follow the chin down and sideways.
      const bool jaw_moves = id == 3 || id == 15;
      for (int other : TranslationalFaps()) {
        if (other == id) continue;
        const core::FapDefinition& other_definition = *core::FindFap(other);
        const int vertex = deformer.FeatureVertex(other);
        Eigen::Vector3d move = displacement(vertex);
        if (jaw_moves && FollowsJaw(rig, vertex)) move -= id == 3 ? Eigen::Vector3d(0, displacement(chin).y(), 0)
                                                                  : Eigen::Vector3d(displacement(chin).x(), 0, 0);
        // What FAP `other` reads at its feature point: the displacement along its direction. A
        // point may move across the directions its FAPs read (a raised lip corner sideways of
        // its stretch); docs/face-model.md says why holding it in every direction creases the skin.
        EXPECT_LT(std::abs(other_definition.direction.dot(move)), kTolerance * std::abs(expected_mm))
            << "FAP " << other << " (" << other_definition.name << ") at feature point " << other_definition.feature_point;
        EXPECT_NEAR(measured[other - 1], 0.0, kTolerance * 1000.0) << "FAP " << other;
        ++checked_pairs;
      }
    }
  }
  EXPECT_GT(checked_pairs, 40 * 40 * 2);
}

TEST(FaceDeformer, SkinnedFapsAddUp) {
  // Linear skinning: two FAPs together move the face as the sum of each alone.
  const FaceDeformer& deformer = ShippedDeformer();
  FapValues both = OneFap(51, 300.0);
  both[59 - 1] = -200.0;
  const Eigen::Matrix3Xf sum = deformer.Deform(OneFap(51, 300.0)) + deformer.Deform(OneFap(59, -200.0)) - deformer.neutral();
  EXPECT_LT((deformer.Deform(both) - sum).cwiseAbs().maxCoeff(), 1e-4f);
}

// The lip corners go back as the jaw drops (rig depth_per_jaw_mm, docs/face-model.md "Lip corners'
// depth"), and only in depth: their height and width are what FAPs 59 / 53 read, and open_jaw must
// leave those alone.
TEST(FaceDeformer, JawDropTakesTheLipCornersBack) {
  const FaceDeformer& deformer = ShippedDeformer();
  const FaceRig& rig = deformer.rig();
  const double value = 500.0;
  const double drop_mm = value * rig.fapu.UnitMm(core::FapUnit::kMNS);
  const Eigen::Matrix3Xf moved = deformer.Deform(OneFap(3, value));
  for (int id : {59, 60, 12, 13}) {
    SCOPED_TRACE("FAP " + std::to_string(id));
    const int corner = deformer.FeatureVertex(id);
    const Eigen::Vector3d move = (moved.col(corner) - deformer.neutral().col(corner)).cast<double>();
    const double expected_mm = rig.FindFap(id)->depth_per_jaw_mm * drop_mm;
    EXPECT_LT(expected_mm, -1.0) << "back by more than a millimetre at half the mouth's height";
    EXPECT_NEAR(move.z(), expected_mm, kTolerance * std::abs(expected_mm));
    EXPECT_LT(move.head<2>().norm(), kTolerance * drop_mm);
  }
}

// A driven point (rig driven_points) lands exactly where its rule puts it, whatever the FAPs' own
// maps give it there, and the FAPs' readings stay as they were (the driven maps have holes there).
TEST(FaceDeformer, DrivenPointsFollowTheirRuleAndLeaveTheReadingsAlone) {
  const FaceDeformer& deformer = ShippedDeformer();
  const FaceRig& rig = ShippedFace().rig;
  ASSERT_FALSE(rig.driven_points.empty());
  // A speech-like frame: smile, cheek lift, stretch, jaw open and shifted, lips pushed.
  FapValues faps = FapValues::Zero();
  for (const auto& [id, value] : std::initializer_list<std::pair<int, double>>{
           {3, 350}, {15, 40}, {6, 120}, {53, 120}, {7, 90}, {54, 90}, {12, 150}, {59, 150}, {13, 110}, {60, 110},
           {41, 160}, {42, 130}, {16, 80}, {52, -60}, {39, 30}})
    faps[id - 1] = value;
  const Eigen::Matrix3Xf moved = deformer.Deform(faps);
  for (const RigDrivenPoint& driven : rig.driven_points) {
    SCOPED_TRACE(driven.point + " " + "xyz"[driven.axis]);
    double expected = 0.0;
    for (const RigDrivenTerm& term : driven.terms) expected += term.share * faps[term.fap - 1];
    expected *= rig.fapu.UnitMm(driven.unit);
    const int v = rig.FeaturePointVertex(driven.point);
    const double got = moved(driven.axis, v) - deformer.neutral()(driven.axis, v);
    EXPECT_GT(std::abs(expected), 0.2) << "mm: the frame moves the point";
    EXPECT_NEAR(got, expected, 1e-3 + 1e-3 * std::abs(expected));
  }
  // Every FAP's reading is its value (lower-lip points relative to the chin, as Measure reads).
  const FapValues measured = deformer.Measure(moved);
  for (const auto& [id, value] : std::initializer_list<std::pair<int, double>>{{3, 350}, {53, 120}, {59, 150}, {41, 160}, {39, 30}, {52, -60}})
    EXPECT_NEAR(measured[id - 1], value, kTolerance * std::abs(value)) << "FAP " << id;
}

// A rig built in code (not read from a file, which RigFromJson checks) that drives a coordinate a
// FAP reads is refused: the driven map would undo that FAP's reading.
TEST(FaceDeformer, RefusesADrivenPointOnACoordinateAFapReads) {
  FaceRig rig = ShippedFace().rig;
  ASSERT_EQ(rig.driven_points[0].point, "5.1");
  rig.driven_points[0].axis = 0;  // puff_l_cheek reads 5.1 x
  try {
    const FaceDeformer deformer(ShippedFace().mesh, rig);
    FAIL() << "a driven point on 5.1 x was accepted";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("5.1"), std::string::npos) << error.what();
  }
}

TEST(FaceDeformer, EyeballsTurnAboutTheirCentresByTheAngle) {
  const FaceDeformer& deformer = ShippedDeformer();
  const FaceRig& rig = ShippedFace().rig;
  const int left_pupil = rig.FeaturePointVertex("3.5"), right_pupil = rig.FeaturePointVertex("3.6");
  auto gaze = [&](const Eigen::Matrix3Xf& v, int pupil, const Eigen::Vector3d& centre) {
    return (v.col(pupil).cast<double>() - centre).normalized().eval();
  };
  const double angle = 0.25;  // rad = 25 000 AU
  // yaw_l_eyeball > 0 turns the left eye toward the face's left (+x); the right eye stays.
  Eigen::Matrix3Xf v = deformer.Deform(OneFap(23, angle / 1e-5));
  Eigen::Vector3d g = gaze(v, left_pupil, rig.left_eye.centre_mm);
  EXPECT_NEAR(std::atan2(g.x(), g.z()), angle, kTolerance * angle);
  EXPECT_NEAR(g.y(), 0.0, 1e-6);
  EXPECT_LT((v.col(right_pupil) - deformer.neutral().col(right_pupil)).norm(), 1e-6f);
  // pitch_r_eyeball > 0 turns the right eye down.
  v = deformer.Deform(OneFap(26, angle / 1e-5));
  g = gaze(v, right_pupil, rig.right_eye.centre_mm);
  EXPECT_NEAR(std::asin(-g.y()), angle, kTolerance * angle);
  // Eyeball radius is kept and no skin vertex moves.
  for (int k = rig.right_eye.vertices.first; k < rig.right_eye.vertices.first + rig.right_eye.vertices.count; ++k)
    EXPECT_NEAR((v.col(k).cast<double>() - rig.right_eye.centre_mm).norm(),
                (deformer.neutral().col(k).cast<double>() - rig.right_eye.centre_mm).norm(), 1e-4);
  EXPECT_EQ(v.leftCols(rig.jaw.cavity.first), deformer.neutral().leftCols(rig.jaw.cavity.first));
  // thrust_l_eyeball moves the left eyeball forward by value × ES.
  v = deformer.Deform(OneFap(27, 100.0));
  EXPECT_NEAR(v(2, left_pupil) - deformer.neutral()(2, left_pupil), 100.0 * rig.fapu.UnitMm(core::FapUnit::kES), 1e-4);
}

TEST(FaceDeformer, HeadRotationsTurnTheWholeFaceAboutThePivot) {
  const FaceDeformer& deformer = ShippedDeformer();
  const FaceRig& rig = ShippedFace().rig;
  const int nose = rig.FeaturePointVertex("9.3");
  const Eigen::Vector3d pivot = rig.head_pivot_mm;
  const double angle = 0.2;
  struct Case {
    int fap;
    Eigen::Vector3d axis;  // MPEG-4 signs: pitch down, yaw toward the face's left, roll toward its right
  };
  for (const Case& c : {Case{48, Eigen::Vector3d::UnitX()}, Case{49, Eigen::Vector3d::UnitY()}, Case{50, Eigen::Vector3d::UnitZ()}}) {
    SCOPED_TRACE("FAP " + std::to_string(c.fap));
    const Eigen::Matrix3Xf v = deformer.Deform(OneFap(c.fap, angle / 1e-5));
    const Eigen::Vector3d expected =
        Eigen::AngleAxisd(angle, c.axis) * (deformer.neutral().col(nose).cast<double>() - pivot) + pivot;
    EXPECT_LT((v.col(nose).cast<double>() - expected).norm(), 1e-3);
    // Rigid: every vertex keeps its distance to the pivot.
    EXPECT_LT(((v.colwise() - pivot.cast<float>()).colwise().norm() -
               (deformer.neutral().colwise() - pivot.cast<float>()).colwise().norm())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-3f);
  }
  // head_pitch > 0 is nose down.
  EXPECT_LT(deformer.Deform(OneFap(48, 10000.0))(1, nose), deformer.neutral()(1, nose));
}

TEST(FaceDeformer, TheJawOpensTheMouthAndCarriesTheLowerTeeth) {
  const FaceDeformer& deformer = ShippedDeformer();
  const FaceRig& rig = ShippedFace().rig;
  const Eigen::Matrix3Xf v = deformer.Deform(OneFap(3, 800.0));
  const double drop = 800.0 * rig.fapu.UnitMm(core::FapUnit::kMNS);
  const int upper = rig.FeaturePointVertex("2.2"), lower = rig.FeaturePointVertex("2.3");
  EXPECT_NEAR((v(1, upper) - v(1, lower)) - (deformer.neutral()(1, upper) - deformer.neutral()(1, lower)), drop, 0.02 * drop);
  // Lower teeth move down about as far as the lip (rigidly with the mandible); the upper teeth stay.
  const int lower_teeth = rig.FeaturePointVertex("9.11"), upper_teeth = rig.FeaturePointVertex("9.10");
  EXPECT_NEAR(deformer.neutral()(1, lower_teeth) - v(1, lower_teeth), drop, 0.2 * drop);
  EXPECT_EQ(v.col(upper_teeth), deformer.neutral().col(upper_teeth));
}

}  // namespace
}  // namespace facecap::face
