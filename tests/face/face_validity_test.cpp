// The deformed face stays a valid surface: no triangle turns over and the lips do not pass
// through each other, over the FAP values synthesis produces and at full jaw opening.
#include <cstdio>

#include <gtest/gtest.h>

#include "core/emotion.h"
#include "core/marker_layout.h"
#include "core/mpeg4/fap_map.h"
#include "core/mpeg4/fap_table.h"
#include "core/mpeg4/fapu.h"
#include "core/speech/viseme_map.h"
#include "sim/articulators.h"
#include "face/mesh_checks.h"
#include "tests/face/face_test_support.h"
#include "tests/test_support.h"

namespace facecap::face {
namespace {

using test::OneFap;
using test::ShippedDeformer;
using test::ShippedFace;

// The range of every marker FAP in facecap's synthesised output (FAPU): min and max over the
// seven emotions' synth/*.fap of `facecap demo` (265 frames each), widened by a quarter. The
// inner-lip FAPs 4–13 equal their outer-lip partners 51–60 there, as in the marker data
// (data/fap_maps/paper29.json gives both the same marker), so they are moved together.
struct Range {
  int id;
  double low, high;
};
constexpr double kMargin = 1.25;
const std::vector<Range>& SynthesisRanges() {
  static const std::vector<Range> ranges = {
      {3, 0, 799},     {4, -151, 42},  {5, -11, 136},  {6, -93, 165},   {7, -94, 165},   {8, -100, 32},  {9, -102, 32},
      {10, -9, 202},   {11, -8, 204},  {12, -320, 162}, {13, -319, 163}, {14, -241, 47},  {15, -2, 2},    {16, -64, 150},
      {17, -14, 168},  {18, -4, 81},   {31, -145, 188}, {32, -146, 188}, {33, -136, 188}, {34, -137, 188}, {35, -96, 150},
      {36, -96, 151},  {37, -1, 64},   {38, -1, 64},   {39, -1, 6},     {40, -1, 6},     {41, -53, 141}, {42, -52, 142}};
  return ranges;
}

// A frame with `id` (and its outer-lip partner) at `value`.
FapValues Coupled(int id, double value) {
  FapValues faps = OneFap(id, value);
  if (id >= 4 && id <= 13) faps[id + 47 - 1] = value;
  return faps;
}

struct Validity {
  int inverted = 0;
  int lip_crossings = 0;
};

Validity Check(const FapValues& faps, bool lips) {
  const FaceMesh& mesh = ShippedFace().mesh;
  static const std::vector<int> surface = test::SurfaceTriangles(mesh);
  static const std::vector<int> mouth = test::MouthTriangles(mesh, ShippedFace().rig);
  const Eigen::Matrix3Xf moved = ShippedDeformer().Deform(faps);
  Validity validity;
  validity.inverted = CountInvertedTriangles(ShippedDeformer().neutral(), moved, mesh.triangles, surface);
  if (lips) validity.lip_crossings = CountIntersectingPairs(moved, mesh.triangles, mouth);
  return validity;
}

TEST(FaceValidity, TheNeutralFaceIsValid) {
  const Validity neutral = Check(FapValues::Zero(), true);
  EXPECT_EQ(neutral.inverted, 0);
  EXPECT_EQ(neutral.lip_crossings, 0);
  EXPECT_GT(test::MouthTriangles(ShippedFace().mesh, ShippedFace().rig).size(), 1000u);
}

TEST(FaceValidity, FullJawOpeningKeepsTheLipsApartAndNoTriangleTurnsOver) {
  for (double open : {400.0, 799.0 * kMargin, 1000.0}) {
    SCOPED_TRACE("open_jaw " + std::to_string(open));
    const Validity v = Check(OneFap(3, open), true);
    EXPECT_EQ(v.inverted, 0);
    EXPECT_EQ(v.lip_crossings, 0);
  }
  // With the jaw pulled back and the lips pushed and spread as speech does at the same time.
  FapValues speech = OneFap(3, 800.0);
  speech[14 - 1] = -240.0;
  speech[16 - 1] = 150.0;
  speech[53 - 1] = speech[6 - 1] = 160.0;
  speech[54 - 1] = speech[7 - 1] = 160.0;
  const Validity v = Check(speech, true);
  EXPECT_EQ(v.inverted, 0);
  EXPECT_EQ(v.lip_crossings, 0);
}

TEST(FaceValidity, EachFapOverTheRangeSynthesisProducesKeepsTheMeshValid) {
  for (const Range& range : SynthesisRanges())
    for (double value : {kMargin * range.low, kMargin * range.high}) {
      if (value == 0.0) continue;
      SCOPED_TRACE("FAP " + std::to_string(range.id) + " at " + std::to_string(value));
      // Turned-over triangles only: a lip pressed onto the other with the jaw closed (FAPs 4, 5,
      // 10, 11 up to their maxima) passes into it, as the face does no collision (docs/face-model.md).
      EXPECT_EQ(Check(Coupled(range.id, value), false).inverted, 0);
    }
}

// Whole poses as facecap's data has them: the simulated actor's articulation for every viseme
// class in every emotion (targets scaled and offset as sim/articulators.h does), turned into
// marker displacements by its shape basis and into FAPs by the paper29 marker map, as prep turns
// a recorded take into FAPs. Every FAP then moves with the others, as in a corpus.
TEST(FaceValidity, TheSimulatedActorsPosesKeepTheMeshValid) {
  const std::filesystem::path layout_file = test::SourceDir() / "data/layouts/paper29.json";
  const core::MarkerLayout layout = core::MarkerLayout::Load(layout_file);
  const core::FapMap map =
      core::FapMap::Load(test::SourceDir() / "data/fap_maps/paper29.json", layout, core::FapuForLayoutFile(layout_file));
  const sim::FaceShapeBasis basis(layout);
  const core::VisemeMap visemes = core::VisemeMap::Default();
  std::vector<std::string> classes;
  for (int c = 0; c < visemes.class_count(); ++c) classes.push_back(visemes.class_name(c));
  const sim::VisemeTargets targets = sim::VisemeTargets::ForClasses(classes);
  // Facial markers' neutral positions in the map's order.
  Eigen::VectorXd neutral = map.x0();
  const std::vector<int> fap_ids = core::MarkerFapIds();
  int poses = 0;
  double widest_open = 0.0;
  for (core::Emotion emotion : core::kAllEmotions) {
    const sim::EmotionStyle style = sim::EmotionStyle::For(emotion);
    for (std::size_t c = 0; c < classes.size(); ++c) {
      sim::ArticulatorVector pose = style.offset;
      for (int a = 0; a < sim::kOralArticulators; ++a)
        pose[static_cast<std::size_t>(a)] += targets.target[c][static_cast<std::size_t>(a)] * style.articulation_gain *
                                             (a == sim::kJawOpen ? style.jaw_gain : 1.0);
      // Marker displacements in layout order → the map's facial markers.
      const Eigen::VectorXd all = basis.Displacement(pose);
      Eigen::VectorXd markers = neutral;
      for (int m = 0; m < map.marker_count(); ++m) {
        const int index = layout.Find(map.marker_names()[static_cast<std::size_t>(m)]);
        markers.segment<3>(3 * m) += all.segment<3>(3 * index);
      }
      const Eigen::VectorXd faps38 = map.ToFaps(markers);
      FapValues faps = FapValues::Zero();
      for (std::size_t k = 0; k < fap_ids.size(); ++k) faps[fap_ids[k] - 1] = faps38[static_cast<Eigen::Index>(k)];
      widest_open = std::max(widest_open, faps[3 - 1]);
      SCOPED_TRACE(std::string(core::ToString(emotion)) + " " + classes[c]);
      const Validity v = Check(faps, classes[c] != "PBM");  // p b m press the lips together
      EXPECT_EQ(v.inverted, 0);
      EXPECT_EQ(v.lip_crossings, 0);
      ++poses;
    }
  }
  EXPECT_EQ(poses, 7 * 25);
  EXPECT_GT(widest_open, 300.0);  // the poses include a wide-open jaw
}

// ±1000 FAPU alone is far outside speech for most FAPs (1000 MW moves a lip corner 48 mm) and,
// with every other feature point held in place, folds skin between neighbouring points. The counts
// are printed for the record; the FAPs whose full range is a real pose must stay valid there.
TEST(FaceValidity, ExtremesOfOneFapAloneStayFiniteAndTheRealOnesValid) {
  const FaceDeformer& deformer = ShippedDeformer();
  std::string table;
  for (int id : deformer.SupportedFaps()) {
    for (double value : {1000.0, -1000.0}) {
      const Eigen::Matrix3Xf moved = deformer.Deform(OneFap(id, value));
      ASSERT_TRUE(moved.allFinite()) << "FAP " << id << " at " << value;
    }
    const core::FapDefinition* definition = core::FindFap(id);
    if (definition->direction.isZero()) continue;  // rotations are rigid
    const int plus = Check(OneFap(id, 1000.0), false).inverted, minus = Check(OneFap(id, -1000.0), false).inverted;
    table += " " + std::to_string(id) + ":" + std::to_string(plus) + "/" + std::to_string(minus);
  }
  std::printf("inverted triangles at +1000/-1000 FAPU, one FAP alone:%s\n", table.c_str());
  EXPECT_EQ(Check(OneFap(3, 1000.0), false).inverted, 0);
  for (int lid = 19; lid <= 22; ++lid)  // 1024 IRISD closes a lid onto the other
    for (double value : {1000.0, -1000.0}) EXPECT_EQ(Check(OneFap(lid, value), false).inverted, 0) << "FAP " << lid << " " << value;
}

}  // namespace
}  // namespace facecap::face
