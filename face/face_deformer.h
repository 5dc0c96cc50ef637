#pragma once
// Animates a rigged face by MPEG-4 FAPs (Beskow & Nordenberg §4.2):
//  - rotations for the FAPs that rotate: open_jaw turns the mandible about the jaw axis (with the
//    condyle's glide, RigJaw), head pitch / yaw / roll turn everything about the head pivot,
//    eyeball yaw / pitch turn each eyeball about its centre;
//  - weighted deformation (skinning) for the others: a FAP moves the vertices around its feature
//    point along its MPEG-4 direction by value × FAPU × w, w = exp(−d²/r²) with d the shortest
//    path along mesh edges from the feature point and r the FAP's radius;
//  - then independence: every weight map is 1 at its own feature point and 0 at every other
//    feature point that a FAP reads along the same axis (holes, face_weights.h), and the jaw's
//    effect at the feature points is corrected per frame to what the FAPs' definitions ask: the
//    chin moves by open_jaw, thrust_jaw and shift_jaw exactly, the lower-lip points follow it down
//    and sideways (as MPEG-4 decoders carry the lower lip with the jaw), every other feature point
//    stays along the axes its FAPs read.
// So moving FAP i changes no other FAP's value, as facecap measures FAPs from markers
// (data/fap_maps/paper29.json: lower-lip vertical FAPs relative to the chin). Details and the
// supported FAPs: docs/face-model.md.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/fap_sequence.h"
#include "face/face_mesh.h"
#include "face/face_rig.h"
#include "face/face_weights.h"

namespace facecap::face {

// One frame of FAP values in FAPU (AU for angles): FAP id k at index k − 1, as a row of
// core::FapSequence::values. FAPs 1 and 2 and those the face does not support are ignored; a
// non-finite value counts as 0 (neutral). open_jaw (unidirectional) below 0 counts as 0: the
// lips already meet on the neutral face.
using FapValues = Eigen::Matrix<double, core::kFapCount, 1>;
// The values of `frame` (unsent FAPs 0; MPEG-4 players that hold the last sent value do so before).
FapValues FapValuesOf(const core::FapSequence& sequence, std::int64_t frame);

class FaceDeformer {
 public:
  // Derives the weight maps from the mesh and the rig (a few hundred ms for the shipped face).
  // Throws Error when the rig does not fit the mesh: a skinned FAP's feature point off the
  // surface, eyeball or teeth ranges that overlap the surface, a jaw system that cannot be solved.
  FaceDeformer(const FaceMesh& mesh, const FaceRig& rig);

  // Vertex positions (3 × vertex_count, mm, head frame) for one frame. `vertices` is resized.
  // Allocation-free once sized; safe to call from several threads on different outputs.
  void Deform(const FapValues& faps, Eigen::Matrix3Xf& vertices) const;
  Eigen::Matrix3Xf Deform(const FapValues& faps) const;

  // The FAP values a mesh shows at the feature points, measured as facecap measures markers:
  // displacement from neutral along each FAP's direction, in its FAPU; for the lower-lip points
  // that follow the jaw the vertical displacement is taken relative to the chin (2.1). NaN for the
  // FAPs that rotate (but the jaw's three), for unsupported FAPs and FAPs 1–2.
  FapValues Measure(const Eigen::Matrix3Xf& vertices) const;

  const Eigen::Matrix3Xf& neutral() const { return neutral_; }
  const FaceRig& rig() const { return rig_; }
  bool Supports(int fap_id) const;
  std::vector<int> SupportedFaps() const;
  // Vertex of a FAP's feature point (-1 for head FAPs and unsupported ones).
  int FeatureVertex(int fap_id) const;
  // The weight map a skinned FAP uses (nullptr for other kinds) and the mandible's.
  const WeightMap* SkinMap(int fap_id) const;
  const WeightMap& jaw_map() const { return jaw_map_; }
  // Non-zero weights over all maps (the per-frame work).
  std::int64_t weight_count() const;

 private:
  struct Constraint {
    int vertex = 0;
    int correction_map[3] = {-1, -1, -1};  // per head axis the map that corrects it; -1: no FAP reads it
    enum Role { kStays, kChin, kFollower } role = kStays;
    float jaw_weight = 0.0f;
    float thrust_weight = 0.0f;
  };
  // A driven point (RigDrivenPoint): per frame its map gets what puts the point at the rule.
  struct Driven {
    int vertex = 0, axis = 0, map = 0;
    std::vector<std::pair<int, float>> terms;  // FAP index (id − 1), mm along `axis` per unit of its value
    float jaw_weight = 0.0f, thrust_weight = 0.0f;
    struct Other {
      int map;
      float weight, depth;  // at the point; depth: per unit along the map's slide axis (axis z only)
    };
    std::vector<Other> others;  // the other maps that reach the point (driven maps excepted)
  };
  struct Eye {
    VertexRange vertices;
    Eigen::Vector3f centre;
    int yaw_fap, pitch_fap, thrust_fap;
  };

  // The driven points' maps and what they read (after the FAPs' and the jaw's maps are built).
  void BuildDrivenPoints(const ConstrainedPoints& points);

  FaceRig rig_;
  Eigen::Matrix3Xf neutral_;
  std::vector<WeightMap> maps_;
  // Per FAP id (index id − 1): the map of a skinned FAP or -1; mm moved per FAPU (direction × unit).
  std::vector<int> fap_map_;
  std::vector<Eigen::Vector3f> fap_step_mm_;
  // Per map, the depth (mm) its weight 1 takes per mm of the jaw's drop (RigFap::depth_per_jaw_mm).
  std::vector<float> map_depth_per_jaw_mm_;
  std::vector<int> fap_vertex_;
  std::vector<bool> supported_;
  std::vector<Constraint> constraints_;
  std::vector<Driven> driven_;
  // Inverse of the driven maps' weights at each other's points (M_ij = w_j(q_i), 1 on the diagonal).
  Eigen::MatrixXf driven_inverse_;
  WeightMap jaw_map_;
  WeightMap thrust_map_;  // the mandible without the lower lip
  int chin_vertex_ = -1;
  Eigen::Vector3d glide_anchor_mm_ = Eigen::Vector3d::Zero();
  std::vector<bool> follower_vertex_;
  Eye eyes_[2];
};

}  // namespace facecap::face
