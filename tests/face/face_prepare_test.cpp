// The face preparation: it reproduces the shipped face byte for byte (so data/faces/mediapipe is
// what `facecap face prepare` makes), the mesh is what a talking head needs, the feature points
// sit where MPEG-4 puts them, and a mesh that is not the canonical one is refused.
#include <set>

#include <gtest/gtest.h>

#include "core/error.h"
#include "face/face_model.h"
#include "face/face_prepare.h"
#include "face/mesh_topology.h"
#include "tests/test_support.h"

namespace facecap::face {
namespace {

std::filesystem::path SourceObj() { return test::SourceDir() / "data/faces/mediapipe_source/canonical_face_model.obj"; }
std::filesystem::path Shipped() { return test::SourceDir() / "data/faces/mediapipe"; }

const PreparedFace& Prepared() {
  static const PreparedFace face = PrepareFace(ReadObj(SourceObj()), SourceObj().string());
  return face;
}

TEST(FacePrepare, ReproducesTheShippedFilesExactly) {
  test::TempDir dir;
  WritePreparedFace(Prepared(), dir.path(), SourceObj().parent_path() / "LICENSE");
  for (const char* file : {"face.obj", "rig.json", "NOTICE", "LICENSE"}) {
    const std::string made = test::ReadText(dir / file), shipped = test::ReadText(Shipped() / file);
    // Not EXPECT_EQ on the texts: half a megabyte of OBJ in a failure message helps nobody.
    EXPECT_TRUE(made == shipped) << file << " (" << made.size() << " bytes made, " << shipped.size()
                                 << " shipped) differs from data/faces/mediapipe: rerun `facecap face prepare "
                                 << "data/faces/mediapipe_source/canonical_face_model.obj --out data/faces/mediapipe --force`";
  }
  // And again, in the same process: nothing depends on state left by the first run.
  const PreparedFace again = PrepareFace(ReadObj(SourceObj()), "elsewhere/canonical_face_model.obj");
  EXPECT_TRUE(RigToJson(again.rig) == RigToJson(Prepared().rig));
  EXPECT_TRUE(ObjText(again.mesh, "x") == ObjText(Prepared().mesh, "x"));
}

TEST(FacePrepare, TheMeshHasTheTalkingHeadsParts) {
  const FaceMesh& mesh = Prepared().mesh;
  EXPECT_GE(mesh.triangle_count(), 14000);
  EXPECT_LE(mesh.triangle_count(), 17000);
  int counts[kFacePartCount] = {};
  for (FacePart part : mesh.parts) ++counts[static_cast<int>(part)];
  EXPECT_EQ(counts[static_cast<int>(FacePart::kSkin)], 852 * 16);  // the cut source, subdivided twice
  for (int part = 1; part < kFacePartCount; ++part) EXPECT_GT(counts[part], 0) << ToString(static_cast<FacePart>(part));
  // The skin has four holes: the rim, the mouth and two eyes; the inner lips close the mouth's.
  Triangles skin, surface;
  for (int t = 0; t < mesh.triangle_count(); ++t) {
    if (mesh.parts[static_cast<std::size_t>(t)] == FacePart::kSkin) skin.push_back(mesh.triangles[static_cast<std::size_t>(t)]);
    if (IsSurface(mesh.parts[static_cast<std::size_t>(t)])) surface.push_back(mesh.triangles[static_cast<std::size_t>(t)]);
  }
  EXPECT_EQ(BoundaryLoops(skin).size(), 4u);
  EXPECT_EQ(BoundaryLoops(surface).size(), 4u);  // the inner lips end in an open ring inside the bowl
  // Every vertex is used; all coordinates are millimetres in a face-sized box.
  std::vector<bool> used(mesh.vertices.size(), false);
  for (const auto& t : mesh.triangles)
    for (int v : t) used[static_cast<std::size_t>(v)] = true;
  EXPECT_EQ(std::count(used.begin(), used.end(), false), 0);
  for (const auto& v : mesh.vertices) EXPECT_LT(v.cwiseAbs().maxCoeff(), 200.0);
}

TEST(FacePrepare, FeaturePointsSitWhereMpeg4PutsThem) {
  const PreparedFace& face = Prepared();
  auto at = [&](const char* id) {
    const int v = face.rig.FeaturePointVertex(id);
    EXPECT_GE(v, 0) << id;
    return face.mesh.vertices[static_cast<std::size_t>(v < 0 ? 0 : v)];
  };
  // Left is +x (the face's left); the two sides mirror each other.
  for (const auto& [left, right] : {std::pair{"2.4", "2.5"}, std::pair{"3.1", "3.2"}, std::pair{"3.5", "3.6"},
                                    std::pair{"3.7", "3.12"}, std::pair{"4.1", "4.2"}, std::pair{"4.5", "4.6"},
                                    std::pair{"5.1", "5.2"}, std::pair{"8.3", "8.4"}, std::pair{"9.1", "9.2"}}) {
    EXPECT_GT(at(left).x(), 5.0) << left;
    EXPECT_NEAR(at(left).x(), -at(right).x(), 2e-4) << left << " / " << right;
    EXPECT_NEAR(at(left).y(), at(right).y(), 2e-4) << left << " / " << right;
  }
  // Top to bottom along the midline: brows, nose tip, bottom of the nose, lips, chin boss, chin.
  EXPECT_GT(at("4.3").y(), at("3.5").y());
  EXPECT_GT(at("3.5").y(), at("9.3").y());
  EXPECT_GT(at("9.3").y(), at("9.15").y());
  EXPECT_GT(at("9.15").y(), at("8.1").y());
  EXPECT_GT(at("8.1").y(), at("2.2").y());
  EXPECT_NEAR(at("2.2").y() - at("2.3").y(), 1.0, 0.05);  // the closed lips' slit
  EXPECT_GT(at("2.3").y(), at("8.2").y());
  EXPECT_GT(at("8.2").y(), at("2.10").y());
  EXPECT_GT(at("2.10").y(), at("2.1").y());
  EXPECT_GT(at("9.3").z(), at("9.15").z() + 10.0);  // the nose tip stands out
  EXPECT_GT(at("2.10").z(), at("2.1").z());         // the chin boss in front of the chin's bottom
  // Inner lip corners inside the outer ones; upper lid above lower lid.
  EXPECT_LT(at("2.4").x(), at("8.3").x());
  EXPECT_GT(at("3.1").y(), at("3.3").y());
  // The mask has no ears and no skull: those points are absent, with the reason.
  for (const char* id : {"10.1", "10.5", "11.4", "11.6", "7.1"}) {
    EXPECT_EQ(face.rig.FeaturePointVertex(id), -1) << id;
  }
  for (const auto& point : face.rig.feature_points) EXPECT_FALSE(point.rule.empty()) << point.id;
  std::set<std::string> ids;
  for (const auto& point : face.rig.feature_points) ids.insert(point.id);
  EXPECT_EQ(ids.size(), face.rig.feature_points.size());
  for (const char* id : {"2.14", "3.14", "4.6", "5.4", "8.10", "9.15", "10.10", "11.3"}) EXPECT_TRUE(ids.count(id)) << id;
}

TEST(FacePrepare, TheFapuAreTheFeaturePointDistances) {
  const PreparedFace& face = Prepared();
  auto at = [&](const char* id) { return face.mesh.vertices[static_cast<std::size_t>(face.rig.FeaturePointVertex(id))]; };
  const core::Fapu& fapu = face.rig.fapu;
  EXPECT_NEAR(fapu.irisd0, at("3.1").y() - at("3.3").y(), 1e-4);
  EXPECT_NEAR(fapu.es0, at("3.5").x() - at("3.6").x(), 1e-4);
  EXPECT_NEAR(fapu.ens0, at("3.5").y() - at("9.15").y(), 1e-4);
  EXPECT_NEAR(fapu.mns0, at("9.15").y() - at("2.2").y(), 1e-4);
  EXPECT_NEAR(fapu.mw0, at("8.3").x() - at("8.4").x(), 1e-4);
  // An adult face's proportions (mm).
  EXPECT_GT(fapu.es0, 55.0);
  EXPECT_LT(fapu.es0, 72.0);
  EXPECT_GT(fapu.mw0, 40.0);
  EXPECT_LT(fapu.mw0, 60.0);
  EXPECT_GT(fapu.mns0, 12.0);
  EXPECT_LT(fapu.mns0, 30.0);
  EXPECT_GT(fapu.ens0, 30.0);
  EXPECT_LT(fapu.ens0, 60.0);
  EXPECT_GT(fapu.irisd0, 4.0);
  EXPECT_LT(fapu.irisd0, 14.0);
}

TEST(FacePrepare, RefusesAMeshThatIsNotTheCanonicalFace) {
  FaceMesh source = ReadObj(SourceObj());
  FaceMesh fewer = source;
  fewer.vertices.pop_back();
  EXPECT_THROW(PrepareFace(fewer, "fewer.obj"), Error);
  // Mirrored left to right: the landmarks no longer sit on the sides they should.
  FaceMesh mirrored = source;
  for (auto& v : mirrored.vertices) v.x() = -v.x();
  try {
    PrepareFace(mirrored, "mirrored.obj");
    FAIL() << "a mirrored face was accepted";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("landmark"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace facecap::face
