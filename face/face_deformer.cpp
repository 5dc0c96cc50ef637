#include "face/face_deformer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <tuple>

#include <Eigen/Geometry>

#include "core/error.h"
#include "core/mpeg4/fap_table.h"
#include "face/face_slide.h"

namespace facecap::face {
namespace {

constexpr double kAngleUnitRad = 1e-5;  // AU

double Value(const FapValues& faps, int id) {
  const double v = faps[id - 1];
  return std::isfinite(v) ? v : 0.0;
}

// The three head / eyeball angles (MPEG-4 signs: pitch positive = down, yaw positive = toward the
// face's left, roll positive = the top toward the face's right): R = Ry(yaw) · Rx(pitch) · Rz(roll).
Eigen::Matrix3f Rotation(double yaw, double pitch, double roll) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix()
      .cast<float>();
}

}  // namespace

FapValues FapValuesOf(const core::FapSequence& sequence, std::int64_t frame) {
  FapValues values;
  for (int id = 1; id <= core::kFapCount; ++id) values[id - 1] = sequence.IsSent(frame, id) ? sequence.Value(frame, id) : 0.0;
  return values;
}

FaceDeformer::FaceDeformer(const FaceMesh& mesh, const FaceRig& rig)
    : rig_(rig),
      fap_map_(core::kFapCount, -1),
      fap_step_mm_(core::kFapCount, Eigen::Vector3f::Zero()),
      fap_vertex_(core::kFapCount, -1),
      supported_(core::kFapCount, false),
      follower_vertex_(static_cast<std::size_t>(mesh.vertex_count()), false) {
  const int n = mesh.vertex_count();
  neutral_.resize(3, n);
  for (int v = 0; v < n; ++v) neutral_.col(v) = mesh.vertices[static_cast<std::size_t>(v)].cast<float>();
  const EdgeGraph graph = SurfaceGraph(mesh);
  auto on_surface = [&](int v) { return graph.offsets[static_cast<std::size_t>(v) + 1] > graph.offsets[static_cast<std::size_t>(v)]; };
  for (const VertexRange* range : {&rig.left_eye.vertices, &rig.right_eye.vertices, &rig.jaw.lower_teeth, &rig.jaw.cavity})
    for (int v = range->first; v < range->first + range->count; ++v)
      if (on_surface(v))
        throw Error("face rig \"" + rig.name + "\": vertex " + std::to_string(v) +
                    " belongs to an eyeball, the lower teeth or the mouth cavity and to the skin surface");

  // Which feature points the deformation holds, and along which axes: those of the skinned FAPs
  // along their directions, and the chin along the jaw FAPs' (MPEG-4 directions are axes).
  auto axis_of = [](const Eigen::Vector3d& direction) {
    int axis = 0;
    direction.cwiseAbs().maxCoeff(&axis);
    return axis;
  };
  const bool has_jaw = rig.FindFap(3) || rig.FindFap(14) || rig.FindFap(15);
  std::vector<std::pair<int, unsigned>> constrained;
  double largest_radius = rig.jaw.chin_radius_mm, largest_plateau = 0.0;
  // A map's plateau: the distance to the point its FAP carries as one body (straight-line here;
  // the exact edge distance is taken below, once the distances are known).
  auto plateau_guess = [&](const RigFap& fap, int vertex) {
    if (fap.plateau_to.empty()) return 0.0;
    return 2.0 * (mesh.vertices[static_cast<std::size_t>(rig.FeaturePointVertex(fap.plateau_to))] -
                  mesh.vertices[static_cast<std::size_t>(vertex)])
                     .norm();
  };
  for (const RigFap& fap : rig.faps) {
    const core::FapDefinition* definition = core::FindFap(fap.id);
    const int index = fap.id - 1;
    supported_[static_cast<std::size_t>(index)] = true;
    if (fap.kind == FapKind::kHead) continue;
    const int vertex = rig.FeaturePointVertex(definition->feature_point);
    fap_vertex_[static_cast<std::size_t>(index)] = vertex;
    if (fap.kind == FapKind::kEyeball) continue;
    fap_step_mm_[static_cast<std::size_t>(index)] = (definition->direction * rig.fapu.UnitMm(definition->unit)).cast<float>();
    if (fap.kind == FapKind::kJaw) {
      if (vertex < 0 || !on_surface(vertex))
        throw Error("face rig "" + rig.name + "": the jaw FAPs need feature point 2.1 (the chin) on the skin surface");
      chin_vertex_ = vertex;
    } else if (vertex < 0 || !on_surface(vertex)) {
      throw Error("face rig "" + rig.name + "": FAP " + std::to_string(fap.id) + "'s feature point " +
                  std::string(definition->feature_point) + " is not a vertex of the skin surface");
    } else {
      largest_radius = std::max(largest_radius, fap.radius_mm);
      largest_plateau = std::max(largest_plateau, plateau_guess(fap, vertex));
    }
    constrained.emplace_back(vertex, 1u << axis_of(definition->direction));
  }
  if (has_jaw) {
    glide_anchor_mm_ = mesh.vertices[static_cast<std::size_t>(rig.FeaturePointVertex(rig.jaw.glide_anchor))];
    for (const std::string& id : rig.jaw.followers) follower_vertex_[static_cast<std::size_t>(rig.FeaturePointVertex(id))] = true;
  }
  // Driven points need distances for their own maps; no other map gets a hole there (axes 0).
  for (const RigDrivenPoint& driven : rig.driven_points) {
    const int vertex = rig.FeaturePointVertex(driven.point);
    if (vertex < 0 || !on_surface(vertex))
      throw Error("face rig \"" + rig.name + "\": driven point " + driven.point + " is not a vertex of the skin surface");
    constrained.emplace_back(vertex, 0u);
    largest_radius = std::max(largest_radius, driven.radius_mm);
  }
  const ConstrainedPoints points =
      ComputeConstrainedPoints(graph, constrained, (rig.skinning.cutoff_radii + 1.0) * largest_radius + largest_plateau);

  // One map per (feature point, radius, axis); the first skinned FAP at a point and axis also
  // corrects the jaw there. The chin gets maps of the chin radius.
  std::map<std::tuple<int, double, int, double>, int> map_of;
  std::map<std::pair<int, int>, int> correction_of;
  std::vector<double> map_radius;
  std::vector<bool> map_slides;
  std::vector<double> map_depth_per_mm;
  auto map_for = [&](int vertex, double radius, int axis, double plateau = 0.0, bool slides = false, double depth_per_mm = 0.0,
                     const std::vector<int>& held = {}) {
    auto [it, inserted] = map_of.emplace(std::tuple{vertex, radius, axis, plateau}, static_cast<int>(maps_.size()));
    if (inserted) {
      maps_.push_back(IndependentSkinMap(points, vertex, radius, rig.skinning, axis, plateau, held));
      map_radius.push_back(radius);
      map_slides.push_back(false);
      map_depth_per_mm.push_back(0.0);
    }
    // Maps are shared by key; a second FAP on the same key cannot ask for other holes or depth.
    if (!inserted && (!held.empty() || (depth_per_mm != 0.0 && depth_per_mm != map_depth_per_mm[static_cast<std::size_t>(it->second)])))
      throw Error("face rig \"" + rig.name + "\": two FAPs share a feature point, radius and axis but not held_at / depth_per_mm");
    map_slides[static_cast<std::size_t>(it->second)] = map_slides[static_cast<std::size_t>(it->second)] || slides;
    if (depth_per_mm != 0.0) map_depth_per_mm[static_cast<std::size_t>(it->second)] = depth_per_mm;
    correction_of.emplace(std::pair{vertex, axis}, it->second);
    return it->second;
  };
  for (const RigFap& fap : rig.faps) {
    if (fap.kind != FapKind::kSkin) continue;
    const int vertex = fap_vertex_[static_cast<std::size_t>(fap.id - 1)];
    const int axis = axis_of(core::FindFap(fap.id)->direction);
    double plateau = 0.0;
    if (!fap.plateau_to.empty()) {
      plateau = points.distances[static_cast<std::size_t>(points.IndexOf(vertex))]
                                [static_cast<std::size_t>(rig.FeaturePointVertex(fap.plateau_to))];
      if (!std::isfinite(plateau))
        throw Error("face rig \"" + rig.name + "\": FAP " + std::to_string(fap.id) + "'s plateau_to " + fap.plateau_to +
                    " is not connected to its feature point over the skin");
    }
    if ((fap.slides || fap.depth_per_mm != 0.0) && points.axes[static_cast<std::size_t>(points.IndexOf(vertex))] >> 2 & 1u)
      throw Error("face rig \"" + rig.name + "\": FAP " + std::to_string(fap.id) +
                  " slides or has depth_per_mm, but a FAP reads its feature point's depth (the slide would move it)");
    std::vector<int> held;
    for (const std::string& id : fap.held_at) {
      held.push_back(rig.FeaturePointVertex(id));
      if (points.IndexOf(held.back()) < 0)
        throw Error("face rig \"" + rig.name + "\": FAP " + std::to_string(fap.id) + " is held_at " + id +
                    ", a point no FAP moves (hold only feature points the rig constrains)");
    }
    fap_map_[static_cast<std::size_t>(fap.id - 1)] = map_for(vertex, fap.radius_mm, axis, plateau, fap.slides, fap.depth_per_mm, held);
  }
  // Maps that go back with the jaw's drop: nowhere a FAP reads depth, so the FAPs stay independent.
  map_depth_per_jaw_mm_.assign(maps_.size(), 0.0f);
  for (const RigFap& fap : rig.faps) {
    if (fap.kind != FapKind::kSkin || fap.depth_per_jaw_mm == 0.0) continue;
    const int m = fap_map_[static_cast<std::size_t>(fap.id - 1)];
    for (std::size_t p = 0; p < points.vertices.size(); ++p)
      if (points.axes[p] >> 2 & 1u && maps_[static_cast<std::size_t>(m)].At(points.vertices[p]) > 1e-6f)
        throw Error("face rig \"" + rig.name + "\": FAP " + std::to_string(fap.id) +
                    " has depth_per_jaw_mm, but its map reaches a point whose depth a FAP reads (vertex " +
                    std::to_string(points.vertices[p]) + ")");
    map_depth_per_jaw_mm_[static_cast<std::size_t>(m)] = static_cast<float>(fap.depth_per_jaw_mm);
  }
  if (has_jaw)
    for (int axis = 0; axis < 3; ++axis)
      if (points.axes[static_cast<std::size_t>(points.IndexOf(chin_vertex_))] >> axis & 1u && !correction_of.count({chin_vertex_, axis}))
        map_for(chin_vertex_, rig.jaw.chin_radius_mm, axis);

  // Per axis, groups of feature points closer than share_within × the smaller radius (union-find).
  std::vector<int> group_of_map(maps_.size(), -1), representatives;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<int> members;  // point indices measured along `axis`
    for (std::size_t p = 0; p < points.vertices.size(); ++p)
      if (points.axes[p] >> axis & 1u) members.push_back(static_cast<int>(p));
    std::vector<int> parent(members.size());
    for (std::size_t k = 0; k < members.size(); ++k) parent[k] = static_cast<int>(k);
    auto root = [&](int k) {
      while (parent[static_cast<std::size_t>(k)] != k) k = parent[static_cast<std::size_t>(k)];
      return k;
    };
    auto radius_of = [&](int p) {
      return map_radius[static_cast<std::size_t>(correction_of.at({points.vertices[static_cast<std::size_t>(p)], axis}))];
    };
    for (std::size_t a = 0; a < members.size(); ++a)
      for (std::size_t b = a + 1; b < members.size(); ++b)
        if (points.distances[static_cast<std::size_t>(members[a])][static_cast<std::size_t>(points.vertices[static_cast<std::size_t>(members[b])])] <
            rig.skinning.share_within * std::min(radius_of(members[a]), radius_of(members[b])))
          parent[static_cast<std::size_t>(root(static_cast<int>(b)))] = root(static_cast<int>(a));
    std::vector<int> size(members.size(), 0);
    for (std::size_t k = 0; k < members.size(); ++k) ++size[static_cast<std::size_t>(root(static_cast<int>(k)))];
    for (std::size_t k = 0; k < members.size(); ++k) {
      const int r = root(static_cast<int>(k));
      if (size[static_cast<std::size_t>(r)] < 2) continue;
      const int group = axis * static_cast<int>(points.vertices.size()) + r;
      const int vertex = points.vertices[static_cast<std::size_t>(members[k])];
      representatives.push_back(correction_of.at({vertex, axis}));
      for (const auto& [key, map] : map_of)
        if (std::get<0>(key) == vertex && std::get<2>(key) == axis) group_of_map[static_cast<std::size_t>(map)] = group;
    }
  }
  ShareOverlaps(maps_, group_of_map, representatives, n);
  // The slide's depth follows the final weights (after sharing).
  const Eigen::Matrix2Xf slopes = SurfaceSlopes(mesh, graph, rig.skinning.slide_max_slope);
  // Points a push FAP carries in depth as one body with its own: no slide moves their depth either.
  std::vector<int> depth_held;
  for (const RigFap& fap : rig.faps)
    if (!fap.plateau_to.empty()) depth_held.push_back(rig.FeaturePointVertex(fap.plateau_to));
  for (const auto& [key, m] : map_of) {
    if (map_slides[static_cast<std::size_t>(m)])
      AddSurfaceSlide(maps_[static_cast<std::size_t>(m)], slopes, points, std::get<0>(key), std::get<1>(key), rig.skinning,
                      std::get<2>(key), depth_held);
    else if (const double depth = map_depth_per_mm[static_cast<std::size_t>(m)]; depth != 0.0) {
      // One slope for the whole map: the same slide with every vertex at the given slope.
      Eigen::Matrix2Xf constant = Eigen::Matrix2Xf::Zero(2, n);
      constant.row(std::get<2>(key)).setConstant(static_cast<float>(depth));
      AddSurfaceSlide(maps_[static_cast<std::size_t>(m)], constant, points, std::get<0>(key), std::get<1>(key), rig.skinning,
                      std::get<2>(key), depth_held);
    }
  }

  if (has_jaw) {
    jaw_map_ = JawWeights(mesh, graph, rig.jaw);
    thrust_map_ = JawWeights(mesh, graph, rig.jaw, false);
  }
  BuildDrivenPoints(points);
  if (has_jaw) {
    for (std::size_t p = 0; p < points.vertices.size(); ++p) {
      Constraint constraint;
      constraint.vertex = points.vertices[p];
      for (int axis = 0; axis < 3; ++axis)
        if (points.axes[p] >> axis & 1u) constraint.correction_map[axis] = correction_of.at({constraint.vertex, axis});
      constraint.role = constraint.vertex == chin_vertex_                               ? Constraint::kChin
                        : follower_vertex_[static_cast<std::size_t>(constraint.vertex)] ? Constraint::kFollower
                                                                                        : Constraint::kStays;
      constraint.jaw_weight = jaw_map_.At(constraint.vertex);
      constraint.thrust_weight = thrust_map_.At(constraint.vertex);
      if (constraint.jaw_weight > 0.0f || constraint.thrust_weight > 0.0f || constraint.role != Constraint::kStays)
        constraints_.push_back(constraint);
    }
  }
  const RigEye* rig_eyes[2] = {&rig.left_eye, &rig.right_eye};
  for (int e = 0; e < 2; ++e)
    eyes_[e] = Eye{rig_eyes[e]->vertices, rig_eyes[e]->centre_mm.cast<float>(), 23 + e, 25 + e, 27 + e};
}

void FaceDeformer::BuildDrivenPoints(const ConstrainedPoints& points) {
  const std::size_t fap_maps = maps_.size();
  for (const RigDrivenPoint& rule : rig_.driven_points) {
    Driven driven;
    driven.vertex = rig_.FeaturePointVertex(rule.point);
    driven.axis = rule.axis;
    driven.map = static_cast<int>(maps_.size());
    if (points.axes[static_cast<std::size_t>(points.IndexOf(driven.vertex))] >> rule.axis & 1u)
      throw Error("face rig \"" + rig_.name + "\": driven point " + rule.point + " along " + "xyz"[rule.axis] +
                  " is read by a FAP there (drive only what no FAP reads)");
    // Holes wherever a FAP reads along the axis: the correction never reaches a reading.
    maps_.push_back(IndependentSkinMap(points, driven.vertex, rule.radius_mm, rig_.skinning, rule.axis));
    const double unit_mm = rig_.fapu.UnitMm(rule.unit);
    for (const RigDrivenTerm& term : rule.terms) driven.terms.emplace_back(term.fap - 1, static_cast<float>(term.share * unit_mm));
    driven.jaw_weight = jaw_map_.At(driven.vertex);
    driven.thrust_weight = thrust_map_.At(driven.vertex);
    for (std::size_t m = 0; m < fap_maps; ++m) {
      const WeightMap& map = maps_[m];
      const auto it = std::lower_bound(map.vertices.begin(), map.vertices.end(), driven.vertex);
      if (it == map.vertices.end() || *it != driven.vertex) continue;
      const auto k = static_cast<std::size_t>(it - map.vertices.begin());
      const float depth = driven.axis == 2 && !map.depth.empty() ? map.depth[k] : 0.0f;
      if (map.weights[k] != 0.0f || depth != 0.0f) driven.others.push_back({static_cast<int>(m), map.weights[k], depth});
    }
    driven_.push_back(std::move(driven));
  }
  // Driven maps along one axis may reach each other's points: solve for all of them at once.
  const auto count = static_cast<Eigen::Index>(driven_.size());
  Eigen::MatrixXf weights = Eigen::MatrixXf::Identity(count, count);
  for (Eigen::Index i = 0; i < count; ++i)
    for (Eigen::Index j = 0; j < count; ++j) {
      const Driven& at = driven_[static_cast<std::size_t>(i)];
      const Driven& by = driven_[static_cast<std::size_t>(j)];
      if (i != j && at.axis == by.axis) weights(i, j) = maps_[static_cast<std::size_t>(by.map)].At(at.vertex);
    }
  driven_inverse_ = weights.inverse();
  if (count > 0 && !driven_inverse_.allFinite())
    throw Error("face rig \"" + rig_.name + "\": the driven points' maps cover each other's points (choose smaller radii)");
}

bool FaceDeformer::Supports(int fap_id) const {
  return fap_id >= 1 && fap_id <= core::kFapCount && supported_[static_cast<std::size_t>(fap_id - 1)];
}

std::vector<int> FaceDeformer::SupportedFaps() const {
  std::vector<int> ids;
  for (int id = 1; id <= core::kFapCount; ++id)
    if (Supports(id)) ids.push_back(id);
  return ids;
}

int FaceDeformer::FeatureVertex(int fap_id) const {
  return Supports(fap_id) ? fap_vertex_[static_cast<std::size_t>(fap_id - 1)] : -1;
}

const WeightMap* FaceDeformer::SkinMap(int fap_id) const {
  if (!Supports(fap_id) || fap_map_[static_cast<std::size_t>(fap_id - 1)] < 0) return nullptr;
  return &maps_[static_cast<std::size_t>(fap_map_[static_cast<std::size_t>(fap_id - 1)])];
}

std::int64_t FaceDeformer::weight_count() const {
  std::int64_t count = static_cast<std::int64_t>(jaw_map_.vertices.size() + thrust_map_.vertices.size());
  for (const WeightMap& map : maps_) count += static_cast<std::int64_t>(map.vertices.size());
  return count;
}

Eigen::Matrix3Xf FaceDeformer::Deform(const FapValues& faps) const {
  Eigen::Matrix3Xf vertices;
  Deform(faps, vertices);
  return vertices;
}

void FaceDeformer::Deform(const FapValues& faps, Eigen::Matrix3Xf& vertices) const {
  vertices = neutral_;
  // Per map, the displacement (mm) its weight 1 stands for this frame.
  thread_local std::vector<Eigen::Vector3f> coefficient;
  coefficient.assign(maps_.size(), Eigen::Vector3f::Zero());
  for (int id = 1; id <= core::kFapCount; ++id) {
    const int map = fap_map_[static_cast<std::size_t>(id - 1)];
    const double value = Value(faps, id);
    if (map >= 0 && value != 0.0)
      coefficient[static_cast<std::size_t>(map)] += static_cast<float>(value) * fap_step_mm_[static_cast<std::size_t>(id - 1)];
  }

  // Where the jaw takes each driven point along its axis (mm).
  thread_local std::vector<float> driven_moved;
  driven_moved.assign(driven_.size(), 0.0f);
  const double drop_mm =
      chin_vertex_ >= 0 && supported_[2] ? std::max(0.0, Value(faps, 3)) * rig_.fapu.UnitMm(core::FapUnit::kMNS) : 0.0;

  // The mandible: rotation about the jaw axis, the condyle's glide, thrust and shift.
  if (chin_vertex_ >= 0) {
    const double thrust_mm = supported_[13] ? Value(faps, 14) * rig_.fapu.UnitMm(core::FapUnit::kMNS) : 0.0;
    const double shift_mm = supported_[14] ? -Value(faps, 15) * rig_.fapu.UnitMm(core::FapUnit::kMW) : 0.0;
    if (drop_mm != 0.0 || thrust_mm != 0.0 || shift_mm != 0.0) {
      const Eigen::Matrix3d rotation =
          Eigen::AngleAxisd(drop_mm / rig_.jaw.rotation_radius_mm, rig_.jaw.axis.normalized()).toRotationMatrix();
      const Eigen::Vector3d& pivot = rig_.jaw.pivot_mm;
      // The glide puts the anchor straight below its neutral place; thrust and shift add to it.
      const Eigen::Vector3d anchor_target = glide_anchor_mm_ + Eigen::Vector3d(0.0, -drop_mm, 0.0);
      // Thrust has a map of its own (the lower lip stays; push_b_lip moves it forward).
      const Eigen::Vector3d translation =
          anchor_target - (rotation * (glide_anchor_mm_ - pivot) + pivot) + Eigen::Vector3d(shift_mm, 0.0, 0.0);
      // motion(p) = rotation · p + offset − p
      const Eigen::Vector3d offset = pivot - rotation * pivot + translation;
      const Eigen::Matrix3f motion_linear = (rotation - Eigen::Matrix3d::Identity()).cast<float>();
      const Eigen::Vector3f motion_offset = offset.cast<float>();
      const WeightMap& jaw = jaw_map_;
      for (std::size_t k = 0; k < jaw.vertices.size(); ++k) {
        const int v = jaw.vertices[k];
        vertices.col(v) += jaw.weights[k] * (motion_linear * neutral_.col(v) + motion_offset);
      }
      if (thrust_mm != 0.0) {
        const float thrust = static_cast<float>(thrust_mm);
        for (std::size_t k = 0; k < thrust_map_.vertices.size(); ++k) vertices(2, thrust_map_.vertices[k]) += thrust_map_.weights[k] * thrust;
      }
      for (std::size_t m = 0; m < map_depth_per_jaw_mm_.size(); ++m)
        coefficient[m].z() += map_depth_per_jaw_mm_[m] * static_cast<float>(drop_mm);
      // What the FAPs' definitions ask at the feature points, and the correction that gives it.
      for (const Constraint& constraint : constraints_) {
        const Eigen::Vector3d p = neutral_.col(constraint.vertex).cast<double>();
        const Eigen::Vector3d moved = constraint.jaw_weight * (rotation * p + offset - p) +
                                      Eigen::Vector3d(0.0, 0.0, constraint.thrust_weight * thrust_mm);
        Eigen::Vector3d wanted = Eigen::Vector3d::Zero();
        if (constraint.role == Constraint::kChin) wanted = {shift_mm, -drop_mm, thrust_mm};
        if (constraint.role == Constraint::kFollower) wanted = {shift_mm, -drop_mm, 0.0};
        // Only along the axes some FAP reads there; elsewhere the skin follows the jaw freely.
        for (int axis = 0; axis < 3; ++axis)
          if (constraint.correction_map[axis] >= 0)
            coefficient[static_cast<std::size_t>(constraint.correction_map[axis])][axis] += static_cast<float>(wanted[axis] - moved[axis]);
      }
      for (std::size_t i = 0; i < driven_.size(); ++i) {
        const Driven& driven = driven_[i];
        const Eigen::Vector3d p = neutral_.col(driven.vertex).cast<double>();
        const Eigen::Vector3d moved = driven.jaw_weight * (rotation * p + offset - p) +
                                      Eigen::Vector3d(0.0, 0.0, driven.thrust_weight * thrust_mm);
        driven_moved[i] = static_cast<float>(moved[driven.axis]);
      }
    }
  }
  // Driven points: the rule's displacement less what every other map gives the point.
  if (!driven_.empty()) {
    thread_local Eigen::VectorXf missing;
    missing.resize(static_cast<Eigen::Index>(driven_.size()));
    for (std::size_t i = 0; i < driven_.size(); ++i) {
      const Driven& driven = driven_[i];
      float wanted = 0.0f;
      for (const auto& [index, mm_per_unit] : driven.terms) {
        // open_jaw below 0 counts as 0, as for the jaw itself.
        const double value = index == 2 ? std::max(0.0, Value(faps, 3)) : Value(faps, index + 1);
        wanted += mm_per_unit * static_cast<float>(value);
      }
      float moved = driven_moved[i];
      for (const Driven::Other& other : driven.others) {
        const Eigen::Vector3f& c = coefficient[static_cast<std::size_t>(other.map)];
        moved += other.weight * c[driven.axis];
        if (other.depth != 0.0f) moved += other.depth * c[maps_[static_cast<std::size_t>(other.map)].slide_axis];
      }
      missing[static_cast<Eigen::Index>(i)] = wanted - moved;
    }
    for (std::size_t i = 0; i < driven_.size(); ++i)
      coefficient[static_cast<std::size_t>(driven_[i].map)][driven_[i].axis] +=
          driven_inverse_.row(static_cast<Eigen::Index>(i)).dot(missing);
  }

  for (std::size_t m = 0; m < maps_.size(); ++m) {
    const Eigen::Vector3f c = coefficient[m];
    if (c.isZero()) continue;
    const WeightMap& map = maps_[m];
    const int* index = map.vertices.data();
    const float* weight = map.weights.data();
    float* out = vertices.data();
    if (map.depth.empty()) {
      for (std::size_t k = 0, size = map.vertices.size(); k < size; ++k) {
        float* p = out + 3 * static_cast<std::ptrdiff_t>(index[k]);
        p[0] += weight[k] * c[0];
        p[1] += weight[k] * c[1];
        p[2] += weight[k] * c[2];
      }
    } else {
      // Skin sliding over bone: the depth that keeps the displacement on the surface.
      const float along = c[map.slide_axis];
      const float* depth = map.depth.data();
      for (std::size_t k = 0, size = map.vertices.size(); k < size; ++k) {
        float* p = out + 3 * static_cast<std::ptrdiff_t>(index[k]);
        p[0] += weight[k] * c[0];
        p[1] += weight[k] * c[1];
        p[2] += weight[k] * c[2] + depth[k] * along;
      }
    }
  }

  for (const Eye& eye : eyes_) {
    const double yaw = supported_[static_cast<std::size_t>(eye.yaw_fap - 1)] ? Value(faps, eye.yaw_fap) * kAngleUnitRad : 0.0;
    const double pitch = supported_[static_cast<std::size_t>(eye.pitch_fap - 1)] ? Value(faps, eye.pitch_fap) * kAngleUnitRad : 0.0;
    const double thrust = supported_[static_cast<std::size_t>(eye.thrust_fap - 1)]
                              ? Value(faps, eye.thrust_fap) * rig_.fapu.UnitMm(core::FapUnit::kES)
                              : 0.0;
    if (yaw == 0.0 && pitch == 0.0 && thrust == 0.0) continue;
    const Eigen::Matrix3f rotation = Rotation(yaw, pitch, 0.0);
    const Eigen::Vector3f centre_after = eye.centre + Eigen::Vector3f(0.0f, 0.0f, static_cast<float>(thrust));
    for (int v = eye.vertices.first; v < eye.vertices.first + eye.vertices.count; ++v)
      vertices.col(v) = rotation * (neutral_.col(v) - eye.centre) + centre_after;
  }

  const double head_pitch = supported_[47] ? Value(faps, 48) * kAngleUnitRad : 0.0;
  const double head_yaw = supported_[48] ? Value(faps, 49) * kAngleUnitRad : 0.0;
  const double head_roll = supported_[49] ? Value(faps, 50) * kAngleUnitRad : 0.0;
  if (head_pitch != 0.0 || head_yaw != 0.0 || head_roll != 0.0) {
    const Eigen::Matrix3f rotation = Rotation(head_yaw, head_pitch, head_roll);
    const Eigen::Vector3f pivot = rig_.head_pivot_mm.cast<float>();
    vertices = (rotation * (vertices.colwise() - pivot)).colwise() + pivot;
  }
}

FapValues FaceDeformer::Measure(const Eigen::Matrix3Xf& vertices) const {
  FapValues values = FapValues::Constant(std::numeric_limits<double>::quiet_NaN());
  if (vertices.cols() != neutral_.cols())
    throw Error("FaceDeformer::Measure: " + std::to_string(vertices.cols()) + " vertices given, the face has " +
                std::to_string(neutral_.cols()));
  auto displacement = [&](int v) { return (vertices.col(v) - neutral_.col(v)).cast<double>().eval(); };
  const Eigen::Vector3d chin = chin_vertex_ >= 0 ? displacement(chin_vertex_) : Eigen::Vector3d::Zero();
  for (const RigFap& fap : rig_.faps) {
    if (fap.kind != FapKind::kSkin && fap.kind != FapKind::kJaw) continue;
    const core::FapDefinition* definition = core::FindFap(fap.id);
    const int vertex = fap_vertex_[static_cast<std::size_t>(fap.id - 1)];
    Eigen::Vector3d moved = displacement(vertex);
    if (fap.kind == FapKind::kSkin && follower_vertex_[static_cast<std::size_t>(vertex)]) moved.y() -= chin.y();
    values[fap.id - 1] = definition->direction.dot(moved) / rig_.fapu.UnitMm(definition->unit);
  }
  return values;
}

}  // namespace facecap::face
