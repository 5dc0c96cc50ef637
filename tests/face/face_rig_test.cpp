// The rig file and the face OBJ: round trips, and bad content refused with errors naming the file
// and the field or line.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "face/face_model.h"
#include "tests/test_support.h"

namespace facecap::face {
namespace {

std::filesystem::path Shipped() { return test::SourceDir() / "data/faces/mediapipe"; }

const FaceModel& Model() {
  static const FaceModel model = LoadFaceModel(Shipped());
  return model;
}

std::string ShippedRigText() { return test::ReadText(Shipped() / "rig.json"); }

TEST(FaceRig, RoundTripsExactly) {
  const std::string text = ShippedRigText();
  const FaceRig rig = RigFromJson(text, "rig.json", Model().mesh.vertex_count());
  EXPECT_EQ(RigToJson(rig), text);
  EXPECT_EQ(rig.name, "mediapipe");
  EXPECT_EQ(rig.faps.size(), 55u);
  EXPECT_EQ(rig.unsupported.size(), 13u);
  EXPECT_EQ(rig.FindFap(3)->kind, FapKind::kJaw);
  EXPECT_EQ(rig.FindFap(23)->kind, FapKind::kEyeball);
  EXPECT_EQ(rig.FindFap(49)->kind, FapKind::kHead);
  EXPECT_EQ(rig.FindFap(51)->kind, FapKind::kSkin);
  EXPECT_GT(rig.FindFap(51)->radius_mm, 0.0);
  EXPECT_EQ(rig.FindFap(43), nullptr);
  ASSERT_EQ(rig.driven_points.size(), 7u);  // 5.1 / 5.2 y, 8.5–8.8 x, 2.10 z
  EXPECT_EQ(rig.driven_points[0].point, "5.1");
  EXPECT_EQ(rig.driven_points[0].axis, 1);
  EXPECT_EQ(rig.driven_points[0].unit, core::FapUnit::kMNS);
  EXPECT_EQ(rig.driven_points[0].terms.size(), 3u);
  EXPECT_EQ(rig.driven_points[0].terms[0].fap, 41);
  // Without the field a rig reads with no driven points (rigs written before it).
  nlohmann::json json = nlohmann::json::parse(text);
  json.erase("driven_points");
  EXPECT_TRUE(RigFromJson(json.dump(), "old_rig.json", Model().mesh.vertex_count()).driven_points.empty());
}

TEST(FaceObj, RoundTripsThroughText) {
  const FaceMesh& mesh = Model().mesh;
  const FaceMesh again = ParseObj(ObjText(mesh, "header\nsecond line"), "again.obj");
  EXPECT_EQ(again.vertices, mesh.vertices);
  EXPECT_EQ(again.triangles, mesh.triangles);
  EXPECT_EQ(again.parts, mesh.parts);
  EXPECT_EQ(ObjText(again, "x"), ObjText(mesh, "x"));
}

TEST(FaceObj, ReadsPolygonsNegativeIndicesAndCornerForms) {
  const FaceMesh mesh = ParseObj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1/1 3//1 4\nusemtl iris\nf -4 -3 -2\n", "q.obj");
  ASSERT_EQ(mesh.triangle_count(), 3);
  EXPECT_EQ(mesh.triangles[0], (std::array<int, 3>{0, 1, 2}));
  EXPECT_EQ(mesh.triangles[1], (std::array<int, 3>{0, 2, 3}));
  EXPECT_EQ(mesh.triangles[2], (std::array<int, 3>{0, 1, 2}));
  EXPECT_EQ(mesh.parts[0], FacePart::kSkin);
  EXPECT_EQ(mesh.parts[2], FacePart::kIris);
}

void ExpectObjError(const std::string& text, const std::string& expected_line, const std::string& expected_words) {
  try {
    ParseObj(text, "bad.obj");
    FAIL() << "accepted: " << text;
  } catch (const FormatError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("bad.obj"), std::string::npos) << message;
    EXPECT_NE(message.find(expected_line), std::string::npos) << message;
    EXPECT_NE(message.find(expected_words), std::string::npos) << message;
  }
}

TEST(FaceObj, BadContentNamesTheLine) {
  ExpectObjError("v 0 0 0\nv 1 x 0\n", "bad.obj:2:", "coordinate");
  ExpectObjError("v 0 0 0\nv 1 1e999 0\n", "bad.obj:2:", "finite");
  ExpectObjError("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "bad.obj:4:", "within the 3 vertices");
  ExpectObjError("v 0 0 0\nv 1 0 0\nf 1 2\n", "bad.obj:3:", "at least 3 corners");
  ExpectObjError("v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl chrome\nf 1 2 3\n", "bad.obj:4:", "face part");
  ExpectObjError("v 0 0\n", "bad.obj:1:", "v x y z");
  ExpectObjError("v 0 0 0\nf 0 1 1\n", "bad.obj:2:", "vertex index");
}

// Replaces the value at `pointer` (a JSON pointer) in the shipped rig and expects a FormatError
// naming the file and `field`.
void ExpectRigError(const std::string& pointer, const nlohmann::json& value, const std::string& field) {
  nlohmann::json json = nlohmann::json::parse(ShippedRigText());
  if (value.is_discarded())
    json.erase(json.find(pointer.substr(1)));
  else
    json[nlohmann::json::json_pointer(pointer)] = value;
  try {
    RigFromJson(json.dump(), "bad_rig.json", Model().mesh.vertex_count());
    FAIL() << "accepted " << pointer << " = " << value.dump();
  } catch (const FormatError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("bad_rig.json"), std::string::npos) << message;
    EXPECT_NE(message.find("\"" + field + "\""), std::string::npos) << message;
  }
}

TEST(FaceRig, BadContentNamesTheFileAndField) {
  const int n = Model().mesh.vertex_count();
  ExpectRigError("/format", "facecap-model", "format");
  ExpectRigError("/version", 2, "version");
  ExpectRigError("/fapu/mns0_mm", -3.0, "fapu.mns0_mm");
  ExpectRigError("/fapu/mw0_mm", "wide", "fapu.mw0_mm");
  ExpectRigError("/feature_points/0/vertex", n, "feature_points[0].vertex");
  ExpectRigError("/feature_points/0/vertex", -1, "feature_points[0].vertex");
  ExpectRigError("/feature_points/1/id", "2.1", "feature_points[1].id");  // a duplicate
  ExpectRigError("/feature_points/1/id", "12.1", "feature_points[1].id");
  ExpectRigError("/faps/1/radius_mm", 0.0, "faps[1].radius_mm");
  ExpectRigError("/faps/1/kind", "jaw", "faps[1].kind");
  ExpectRigError("/faps/1/id", 99, "faps[1].id");
  ExpectRigError("/faps/1/id", 3, "faps[1].id");  // listed twice
  ExpectRigError("/faps/3/depth_per_mm", 3.0, "faps[3].depth_per_mm");      // stretch_l_cornerlip: beyond ±2
  ExpectRigError("/faps/3/depth_per_mm", "back", "faps[3].depth_per_mm");
  ExpectRigError("/faps/13/depth_per_mm", 0.1, "faps[13].depth_per_mm");     // push_b_lip moves along depth
  ExpectRigError("/faps/9/depth_per_jaw_mm", 1.5, "faps[9].depth_per_jaw_mm");   // raise_l_cornerlip: beyond ±1
  ExpectRigError("/faps/9/depth_per_jaw_mm", "back", "faps[9].depth_per_jaw_mm");
  ExpectRigError("/faps/13/depth_per_jaw_mm", -0.1, "faps[13].depth_per_jaw_mm");  // push_b_lip moves along depth
  ExpectRigError("/faps/13/held_at/0", "2.3", "faps[13].held_at[0]");        // push_b_lip's own point
  ExpectRigError("/faps/13/held_at/1", "2.99", "faps[13].held_at[1]");
  ExpectRigError("/faps/13/held_at", "8.3", "faps[13].held_at");
  ExpectRigError("/jaw/axis", nlohmann::json::array({0, 0, 0}), "jaw.axis");
  ExpectRigError("/jaw/pivot_mm", nlohmann::json::array({0, 1}), "jaw.pivot_mm");
  ExpectRigError("/jaw/upper_lip_contour/2", n + 5, "jaw.upper_lip_contour[2]");
  ExpectRigError("/jaw/followers/0", "2.99", "jaw.followers[0]");
  ExpectRigError("/jaw/rigid_below_y_mm", 1e3, "jaw.rigid_below_y_mm");
  ExpectRigError("/jaw/lower_teeth/vertex_count", n, "jaw.lower_teeth.vertex_count");
  ExpectRigError("/eyes/left/centre_mm/1", "up", "eyes.left.centre_mm[1]");
  ExpectRigError("/skinning/hole_fraction", 2.0, "skinning.hole_fraction");
  ExpectRigError("/mesh", "../face.obj", "mesh");
  ExpectRigError("/jaw", nlohmann::json::value_t::discarded, "jaw");
  // Driven points (driven_points[0] is the cheek 5.1 along y).
  ExpectRigError("/driven_points/0/point", "2.99", "driven_points[0].point");
  ExpectRigError("/driven_points/0/axis", "x", "driven_points[0].axis");  // puff_l_cheek reads 5.1 x
  ExpectRigError("/driven_points/0/axis", "up", "driven_points[0].axis");
  ExpectRigError("/driven_points/0/unit", "AU", "driven_points[0].unit");
  ExpectRigError("/driven_points/0/radius_mm", 0.0, "driven_points[0].radius_mm");
  ExpectRigError("/driven_points/0/terms/0/fap", 23, "driven_points[0].terms[0].fap");  // an eyeball
  ExpectRigError("/driven_points/0/terms/0/fap", 43, "driven_points[0].terms[0].fap");  // unsupported
  ExpectRigError("/driven_points/0/terms/0/share", 2.5, "driven_points[0].terms[0].share");
  ExpectRigError("/driven_points/0/terms", "41", "driven_points[0].terms");
  ExpectRigError("/driven_points/1/point", "5.1", "driven_points[1].point");  // 5.1 y driven twice
  // A skinned FAP whose feature point has no vertex.
  nlohmann::json json = nlohmann::json::parse(ShippedRigText());
  for (auto& point : json["feature_points"])
    if (point["id"] == "4.1") point["vertex"] = nullptr;
  try {
    RigFromJson(json.dump(), "bad_rig.json", n);
    FAIL() << "a skinned FAP without its feature point was accepted";
  } catch (const FormatError& error) {
    EXPECT_NE(std::string(error.what()).find("4.1"), std::string::npos) << error.what();
  }
  EXPECT_THROW(RigFromJson("{\"format\": ", "bad_rig.json", n), FormatError);
  EXPECT_THROW(RigFromJson("[]", "bad_rig.json", n), FormatError);
}

TEST(FaceModel, MissingFilesAreIoErrors) {
  test::TempDir dir;
  EXPECT_THROW(LoadFaceModel(dir.path()), IoError);
  test::WriteText(dir / "rig.json", ShippedRigText());
  EXPECT_THROW(LoadFaceModel(dir.path()), IoError);  // no face.obj beside it
  // A mesh with fewer vertices than the rig's indices: the rig names the field.
  test::WriteText(dir / "face.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_THROW(LoadFaceModel(dir.path()), FormatError);
}

}  // namespace
}  // namespace facecap::face
