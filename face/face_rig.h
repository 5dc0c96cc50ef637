#pragma once
// The model description of a face (docs/face-model.md): which vertex carries each MPEG-4 feature
// point, the face's FAPU, how every supported FAP deforms it (skinning radius, jaw, eyeball and
// head rotations), and the parts a rotation moves. Weights are not stored: FaceDeformer derives
// them from this description and the mesh, so another face is rigged by writing this file.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/mpeg4/fap_table.h"
#include "core/mpeg4/fapu.h"

namespace facecap::face {

struct RigFeaturePoint {
  std::string id;    // "2.1", "8.3", …
  int vertex = -1;   // -1: the face has no vertex for it (e.g. ears on a mask)
  std::string rule;  // how the vertex was chosen, for people
};

enum class FapKind {
  kSkin,     // weighted deformation around the FAP's feature point, along its MPEG-4 direction
  kJaw,      // open_jaw (rotation about the jaw axis), thrust_jaw, shift_jaw: the mandible
  kEyeball,  // yaw / pitch (rotation about the eyeball centre), thrust (translation)
  kHead,     // head pitch / yaw / roll: the whole face about the head pivot (feature point 7.1)
};
const char* ToString(FapKind kind);  // "skin", "jaw", "eyeball", "head"

struct RigFap {
  int id = 0;
  FapKind kind = FapKind::kSkin;
  double radius_mm = 0.0;  // kSkin: the influence radius r of w = exp(−d²/r²)
  // kSkin: the FAP moves skin over bone (lip corners over the dental arch, brows over the forehead,
  // cheeks over the cheek bone, the chin over the mandible), so its depth follows the surface
  // (face_slide.h). Only for FAPs that move along x or y.
  bool slides = false;
  // kSkin: a feature point this FAP carries as one body with its own (push_t_lip carries the outer
  // upper lip 8.1 with the inner 2.2): the map is 1 out to that point's distance. Empty: none.
  std::string plateau_to;
  // kSkin, x or y FAPs that do not slide: the depth (mm) the whole map takes per mm along the
  // FAP's axis — one slope for the map, not the per-vertex tangent plane (the lip corners: their
  // inner and outer lip move as one, so they keep their shape; face_slide.h). 0: none.
  double depth_per_mm = 0.0;
  // kSkin: feature points the map leaves where they are along its axis although no FAP reads them
  // there (push_t_lip / push_b_lip and the lip corners: the lips protrude, the corners stay on the
  // dental arch). Each gets an independence hole (face_weights.h).
  std::vector<std::string> held_at;
  // kSkin: the depth (mm) the whole map takes per mm of the jaw's drop (open_jaw × MNS): the lip
  // corners go back as the mandible turns (face_prepare.cpp, "Lip corners' depth"). 0: none. The
  // map must be 0 wherever a FAP reads depth (FaceDeformer checks).
  double depth_per_jaw_mm = 0.0;
};

struct VertexRange {
  int first = 0;
  int count = 0;
  bool Contains(int vertex) const { return vertex >= first && vertex < first + count; }
};

struct RigEye {
  VertexRange vertices;                                  // the eyeball's vertices (white, iris, pupil)
  Eigen::Vector3d centre_mm = Eigen::Vector3d::Zero();   // rotation centre
};

struct RigJaw {
  Eigen::Vector3d pivot_mm = Eigen::Vector3d::Zero();  // a point on the jaw (condyle) axis
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();     // direction (any length); positive rotation lowers the chin
  // open_jaw turns the mandible by θ = drop / rotation_radius_mm while the condyle glides so that
  // the glide anchor moves straight down by the drop (open_jaw × MNS).
  double rotation_radius_mm = 250.0;
  std::string glide_anchor = "2.3";
  // The jaw's weight map is harmonic on the surface with these fixed values: 0 on the upper lip's
  // inner and outer contours and above fixed_above_y_mm, 1 below rigid_below_y_mm, and on the lower
  // lip a linear ramp in x from 0 at the corners (the outer contour's for that contour, the inner
  // contour's for it and the skin between them) to 1 over `corner_ramp` of the inner contour's
  // half width. Contours run from the left corner to the right one.
  std::vector<int> upper_lip_contour;
  std::vector<int> lower_lip_contour;
  // The outer-lip (vermilion border) contours, corner to corner.
  std::vector<int> upper_lip_outer_contour;
  std::vector<int> lower_lip_outer_contour;
  double corner_ramp = 0.4;
  double fixed_above_y_mm = 0.0;
  double rigid_below_y_mm = 0.0;
  // Feature points that follow the jaw down (open_jaw) and sideways (shift_jaw), as MPEG-4
  // decoders carry the lower lip with the jaw; their FAPs are measured relative to the chin.
  std::vector<std::string> followers;
  double chin_radius_mm = 20.0;       // radius of the correction map at 2.1 (no skinned FAP there)
  VertexRange lower_teeth;            // move rigidly with the mandible
  VertexRange cavity;                 // the mouth bowl: its lower half moves with the mandible
  double cavity_hinge_y_mm = 0.0;     // where the bowl's weight is 0.5
  double cavity_blend_mm = 8.0;       // over which it goes from 0 (above) to 1 (below)
};

struct RigSkinning {
  double cutoff_radii = 3.0;   // weights are zero beyond cutoff_radii × r (exp(−9) ≈ 1e-4)
  double hole_fraction = 0.5;  // the independence holes' radius, as a share of the distance between feature points
  double share_within = 0.75;  // feature points closer than this × the smaller radius share out their overlap
  double slide_max_slope = 1.0;  // the surface slide's depth per mm along x or y is limited to this (45°)
};

// A point no FAP reads along `axis` whose motion there anatomy ties to FAPs that read other points
// (the cheek at 5.1 rises with the cheekbone's lift, less the part of that lift the corner raise
// gives it): the deformer puts the point at unit × Σ share × term FAP's value along `axis`, through
// a map of its own around the point (radius_mm, with the independence holes), whatever the other
// maps give it there. So the rule is exact at the point and no FAP's reading changes. Shares are in
// FAPU: `unit` per unit of the term FAP's own FAPU (a ratio measured on an actor in FAPU carries
// over to any face, as the FAPs themselves do); open_jaw counts from 0, as the jaw does.
struct RigDrivenTerm {
  int fap = 0;  // a supported skin or jaw FAP
  double share = 0.0;
};
struct RigDrivenPoint {
  std::string point;  // feature point id with a skin vertex
  int axis = 0;       // head axis 0 x, 1 y, 2 z; no FAP may read the point along it
  core::FapUnit unit = core::FapUnit::kMNS;  // not AU
  double radius_mm = 0.0;
  std::vector<RigDrivenTerm> terms;
  std::string rule;  // where the shares come from, for people
};

struct UnsupportedFap {
  int id = 0;
  std::string reason;
};

struct FaceRig {
  std::string name;
  std::string description;
  std::string mesh_file = "face.obj";  // beside the rig file
  core::Fapu fapu;                     // the face's own FAPU (neutral distances, mm)
  std::vector<RigFeaturePoint> feature_points;
  std::vector<RigFap> faps;            // supported FAPs, ascending id
  std::vector<UnsupportedFap> unsupported;
  RigEye left_eye, right_eye;
  RigJaw jaw;
  Eigen::Vector3d head_pivot_mm = Eigen::Vector3d::Zero();  // feature point 7.1, top of the spine
  RigSkinning skinning;
  std::vector<RigDrivenPoint> driven_points;  // optional

  // The vertex of feature point `id`, or -1 when it is absent or not listed.
  int FeaturePointVertex(std::string_view id) const;
  const RigFap* FindFap(int id) const;
};

// The rig file (JSON, docs/face-model.md). Deterministic text.
std::string RigToJson(const FaceRig& rig);
// Parses and validates a rig for a mesh of `vertex_count` vertices: every field's type and range,
// vertex indices within the mesh, feature point ids unique, FAP kinds matching the MPEG-4 table,
// each supported FAP's feature point present with a vertex. Throws FormatError naming
// `source_name` and the field (e.g. `face rig field "faps[4].radius_mm": a number > 0 …`).
FaceRig RigFromJson(std::string_view text, const std::string& source_name, int vertex_count);
FaceRig ReadRig(const std::filesystem::path& path, int vertex_count);

}  // namespace facecap::face
