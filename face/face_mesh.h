#pragma once
// A face mesh: vertices in the MPEG-4 head frame (mm), triangles, and one part per triangle so a
// renderer can colour skin, mouth cavity, teeth and eyes differently. Read from and written to
// Wavefront OBJ (the part is the triangle's `usemtl` name).
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace facecap::face {

enum class FacePart : std::uint8_t {
  kSkin,         // the face surface
  kLipInner,     // the inner surface of the lips, from the inner-lip contour into the mouth
  kMouthCavity,  // the dark bowl behind the lips
  kUpperTeeth,
  kLowerTeeth,
  kEyeWhite,  // sclera
  kIris,
  kPupil,
};
inline constexpr int kFacePartCount = 8;

// "skin", "lip_inner", "mouth_cavity", "upper_teeth", "lower_teeth", "eye_white", "iris", "pupil".
const char* ToString(FacePart part);
// The part named `name` (as ToString writes it); false when there is none.
bool FacePartFromString(std::string_view name, FacePart& part);
// The parts the FAP skinning deforms as one connected surface (skin and inner lips).
inline bool IsSurface(FacePart part) { return part == FacePart::kSkin || part == FacePart::kLipInner; }

struct FaceMesh {
  std::vector<Eigen::Vector3d> vertices;         // mm, head frame
  std::vector<std::array<int, 3>> triangles;     // counter-clockwise seen from outside
  std::vector<FacePart> parts;                   // one per triangle

  int vertex_count() const { return static_cast<int>(vertices.size()); }
  int triangle_count() const { return static_cast<int>(triangles.size()); }
  void AddTriangle(int a, int b, int c, FacePart part) {
    triangles.push_back({a, b, c});
    parts.push_back(part);
  }
};

// Parses OBJ text: `v x y z` (extra w ignored), `f` with `i`, `i/t`, `i//n` or `i/t/n` corners
// (1-based or negative relative indices; polygons are split into a fan of triangles), `usemtl`
// naming a FacePart (a file without usemtl is all skin). Other statements (vt, vn, o, g, s,
// mtllib, comments) are ignored. Throws FormatError naming `source_name` and the line: a number
// that does not parse, an index out of range, a face with fewer than 3 corners, an unknown part.
FaceMesh ParseObj(std::string_view text, const std::string& source_name);
// ParseObj of a file; IoError when it cannot be read.
FaceMesh ReadObj(const std::filesystem::path& path);
// OBJ text: `header` as comment lines, vertices with 4 decimals (0.1 µm), triangles grouped by
// `usemtl` whenever the part changes. Deterministic: the same mesh gives the same bytes.
std::string ObjText(const FaceMesh& mesh, const std::string& header);

}  // namespace facecap::face
