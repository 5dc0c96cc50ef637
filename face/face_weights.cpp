#include "face/face_weights.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "core/error.h"

namespace facecap::face {
namespace {

constexpr float kSmallestWeight = 1e-6f;  // below this a weight moves a vertex < 0.1 µm at any FAP value

double SmoothStep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// Even-odd rule.
bool InsidePolygon(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& p) {
  bool inside = false;
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d& b = polygon[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) inside = !inside;
  }
  return inside;
}

}  // namespace

float WeightMap::At(int vertex) const {
  const auto it = std::lower_bound(vertices.begin(), vertices.end(), vertex);
  return it != vertices.end() && *it == vertex ? weights[static_cast<std::size_t>(it - vertices.begin())] : 0.0f;
}

int ConstrainedPoints::IndexOf(int vertex) const {
  const auto it = std::lower_bound(vertices.begin(), vertices.end(), vertex);
  return it != vertices.end() && *it == vertex ? static_cast<int>(it - vertices.begin()) : -1;
}

EdgeGraph SurfaceGraph(const FaceMesh& mesh) {
  Triangles surface;
  for (int t = 0; t < mesh.triangle_count(); ++t)
    if (IsSurface(mesh.parts[static_cast<std::size_t>(t)])) surface.push_back(mesh.triangles[static_cast<std::size_t>(t)]);
  return BuildEdgeGraph(mesh.vertices, surface);
}

ConstrainedPoints ComputeConstrainedPoints(const EdgeGraph& graph, const std::vector<std::pair<int, unsigned>>& axes_of_vertex,
                                           double max_distance_mm) {
  std::map<int, unsigned> merged;
  for (const auto& [vertex, axes] : axes_of_vertex) merged[vertex] |= axes;
  ConstrainedPoints points;
  for (const auto& [vertex, axes] : merged) {
    points.vertices.push_back(vertex);
    points.axes.push_back(axes);
    points.distances.push_back(EdgeDistances(graph, vertex, max_distance_mm));
  }
  return points;
}

WeightMap IndependentSkinMap(const ConstrainedPoints& points, int centre, double radius_mm, const RigSkinning& skinning,
                             int axis, double plateau_mm, const std::vector<int>& held_vertices) {
  const int centre_index = points.IndexOf(centre);
  FACECAP_CHECK(centre_index >= 0);
  const std::vector<double>& own = points.distances[static_cast<std::size_t>(centre_index)];
  const double support = plateau_mm + skinning.cutoff_radii * radius_mm;
  // The other constrained points inside the support, each with its hole radius.
  struct Hole {
    const std::vector<double>* distance;
    double inverse_s2;
  };
  std::vector<Hole> holes;
  double at_centre = 1.0;
  for (std::size_t q = 0; q < points.vertices.size(); ++q) {
    const bool held = std::find(held_vertices.begin(), held_vertices.end(), points.vertices[q]) != held_vertices.end();
    if (static_cast<int>(q) == centre_index || !(points.axes[q] >> axis & 1u || held)) continue;
    const double d = own[static_cast<std::size_t>(points.vertices[q])];
    if (!(d < support)) continue;
    const double s = std::min(radius_mm, skinning.hole_fraction * d);
    const Hole hole{&points.distances[q], 1.0 / (s * s)};
    const double dq = (*hole.distance)[static_cast<std::size_t>(centre)];
    at_centre *= 1.0 - std::exp(-dq * dq * hole.inverse_s2);
    holes.push_back(hole);
  }
  WeightMap map;
  const double inverse_r2 = 1.0 / (radius_mm * radius_mm);
  for (std::size_t v = 0; v < own.size(); ++v) {
    const double d = own[v];
    if (!(d < support)) continue;
    const double beyond = std::max(0.0, d - plateau_mm);
    double w = std::exp(-beyond * beyond * inverse_r2);
    for (const Hole& hole : holes) {
      const double dq = (*hole.distance)[v];
      if (dq < std::numeric_limits<double>::infinity()) w *= 1.0 - std::exp(-dq * dq * hole.inverse_s2);
    }
    w /= at_centre;
    if (static_cast<int>(v) == centre) w = 1.0;  // exact, whatever the rounding of the product
    if (w >= kSmallestWeight) {
      map.vertices.push_back(static_cast<int>(v));
      map.weights.push_back(static_cast<float>(w));
    }
  }
  return map;
}

// max(1, sum) with its corner rounded (C1): 1 up to a sum of 1, a parabola over the next
// kShareBlend, then sum − kShareBlend / 2. A plain max(1, sum) leaves a crease in the skin along the
// line where the sum crosses 1 (visible in shading, boxy because edge distances are); the group
// then moves at most (1 + b) / (1 + b/2) − 1 ≈ 7 % more than its points around them. A wider blend
// (0.25, 0.5) smooths the crease more but turned triangles over in the validity tests.
constexpr double kShareBlend = 0.15;
double SharedDivisor(double sum) {
  if (sum <= 1.0) return 1.0;
  if (sum <= 1.0 + kShareBlend) return 1.0 + (sum - 1.0) * (sum - 1.0) / (2.0 * kShareBlend);
  return sum - 0.5 * kShareBlend;
}

void ShareOverlaps(std::vector<WeightMap>& maps, const std::vector<int>& group_of_map, const std::vector<int>& representatives,
                   int vertex_count) {
  int groups = 0;
  for (int g : group_of_map) groups = std::max(groups, g + 1);
  std::vector<std::vector<double>> total(static_cast<std::size_t>(groups));
  for (int m : representatives) {
    const int g = group_of_map[static_cast<std::size_t>(m)];
    if (g < 0) continue;
    auto& sum = total[static_cast<std::size_t>(g)];
    if (sum.empty()) sum.assign(static_cast<std::size_t>(vertex_count), 0.0);
    const WeightMap& map = maps[static_cast<std::size_t>(m)];
    for (std::size_t k = 0; k < map.vertices.size(); ++k) sum[static_cast<std::size_t>(map.vertices[k])] += map.weights[k];
  }
  for (std::size_t m = 0; m < maps.size(); ++m) {
    const int g = group_of_map[m];
    if (g < 0 || total[static_cast<std::size_t>(g)].empty()) continue;
    WeightMap& map = maps[m];
    for (std::size_t k = 0; k < map.vertices.size(); ++k)
      map.weights[k] = static_cast<float>(map.weights[k] / SharedDivisor(total[static_cast<std::size_t>(g)][static_cast<std::size_t>(map.vertices[k])]));
  }
}

WeightMap JawWeights(const FaceMesh& mesh, const EdgeGraph& graph, const RigJaw& jaw, bool carry_lower_lip) {
  const int n = mesh.vertex_count();
  // -1: free; otherwise the fixed value.
  std::vector<double> fixed(static_cast<std::size_t>(n), -1.0);
  std::vector<bool> on_surface(static_cast<std::size_t>(n), false);
  for (int v = 0; v < n; ++v) on_surface[static_cast<std::size_t>(v)] = graph.offsets[static_cast<std::size_t>(v) + 1] > graph.offsets[static_cast<std::size_t>(v)];
  for (int v = 0; v < n; ++v) {
    if (!on_surface[static_cast<std::size_t>(v)]) continue;
    const double y = mesh.vertices[static_cast<std::size_t>(v)].y();
    if (y >= jaw.fixed_above_y_mm) fixed[static_cast<std::size_t>(v)] = 0.0;
    if (y <= jaw.rigid_below_y_mm) fixed[static_cast<std::size_t>(v)] = 1.0;
  }
  // The lips win over the heights. The upper lip and the corners stay. The lower lip is fixed to a
  // ramp in x that rises linearly from 0 at the corners to 1 over corner_ramp of the half mouth
  // width: the inner contour and the skin between the contours from the inner corners, the outer
  // contour from the outer corners. An opening jaw thus pulls the lower lip down in an arc
  // instead of tearing it from corners that open_jaw must not move, and inside the lip the weight
  // never grows upward: that is what turns triangles over as the jaw drops (the vertical map
  // y − drop·w(y) folds where drop · ∂w/∂y > 1), as a harmonic fill between the contours did.
  for (const std::vector<int>* upper : {&jaw.upper_lip_contour, &jaw.upper_lip_outer_contour})
    for (int v : *upper) fixed[static_cast<std::size_t>(v)] = 0.0;
  const double half_width = 0.5 * std::abs(mesh.vertices[static_cast<std::size_t>(jaw.lower_lip_contour.front())].x() -
                                          mesh.vertices[static_cast<std::size_t>(jaw.lower_lip_contour.back())].x());
  if (!(half_width > 1e-6))
    throw Error("face rig: jaw.lower_lip_contour's ends (the mouth corners) must lie apart in x");
  const double ramp = jaw.corner_ramp * half_width;
  // Linear, not a smooth step: its steepest slope is what folds triangles near the corners (see
  // docs/face-model.md), and a line has the smallest steepest slope for the rise.
  auto ramp_from_corners_of = [&](const std::vector<int>& contour) {
    const double a = mesh.vertices[static_cast<std::size_t>(contour.front())].x();
    const double b = mesh.vertices[static_cast<std::size_t>(contour.back())].x();
    return [=](double x) { return std::clamp(std::min(std::max(a, b) - x, x - std::min(a, b)) / ramp, 0.0, 1.0); };
  };
  const auto ramp_inner = ramp_from_corners_of(jaw.lower_lip_contour);
  const auto ramp_outer = ramp_from_corners_of(jaw.lower_lip_outer_contour);
  auto inner_ramp = [&](double x) { return carry_lower_lip ? ramp_inner(x) : 0.0; };
  auto outer_ramp = [&](double x) { return carry_lower_lip ? ramp_outer(x) : 0.0; };
  // The lower lip in the x-y plane: the outer contour, then the inner one back. Inside it the
  // inner contour's ramp; the outer contour's corners lie farther out, so at any x its ramp is at
  // least the inner one's and the weight only grows downward.
  std::vector<Eigen::Vector2d> lip;
  for (int v : jaw.lower_lip_outer_contour) lip.push_back(mesh.vertices[static_cast<std::size_t>(v)].head<2>());
  for (auto it = jaw.lower_lip_contour.rbegin(); it != jaw.lower_lip_contour.rend(); ++it)
    lip.push_back(mesh.vertices[static_cast<std::size_t>(*it)].head<2>());
  for (int v = 0; v < n; ++v)
    if (on_surface[static_cast<std::size_t>(v)] && InsidePolygon(lip, mesh.vertices[static_cast<std::size_t>(v)].head<2>()))
      fixed[static_cast<std::size_t>(v)] = inner_ramp(mesh.vertices[static_cast<std::size_t>(v)].x());
  // The inner lips' surface behind the contours (the mucosa, on the teeth): the upper one stays
  // with the upper lip, the lower one moves as its contour does at the same x. Left free, the
  // harmonic fill kept the lower sheet's far edge high while its contour dropped with the jaw, so
  // the sheet turned to face forward and the lower lip looked folded at wide openings.
  std::vector<bool> on_skin(static_cast<std::size_t>(n), false), on_inner_lip(static_cast<std::size_t>(n), false);
  for (int t = 0; t < mesh.triangle_count(); ++t)
    for (int corner : mesh.triangles[static_cast<std::size_t>(t)]) {
      if (mesh.parts[static_cast<std::size_t>(t)] == FacePart::kSkin) on_skin[static_cast<std::size_t>(corner)] = true;
      if (mesh.parts[static_cast<std::size_t>(t)] == FacePart::kLipInner) on_inner_lip[static_cast<std::size_t>(corner)] = true;
    }
  const double mouth_line_y = 0.5 * (mesh.vertices[static_cast<std::size_t>(jaw.lower_lip_contour.front())].y() +
                                     mesh.vertices[static_cast<std::size_t>(jaw.lower_lip_contour.back())].y());
  for (int v = 0; v < n; ++v)
    if (on_inner_lip[static_cast<std::size_t>(v)] && !on_skin[static_cast<std::size_t>(v)]) {
      const Eigen::Vector3d& p = mesh.vertices[static_cast<std::size_t>(v)];
      fixed[static_cast<std::size_t>(v)] = p.y() < mouth_line_y ? inner_ramp(p.x()) : 0.0;
    }
  for (int v : jaw.lower_lip_outer_contour) fixed[static_cast<std::size_t>(v)] = outer_ramp(mesh.vertices[static_cast<std::size_t>(v)].x());
  for (int v : jaw.lower_lip_contour) fixed[static_cast<std::size_t>(v)] = inner_ramp(mesh.vertices[static_cast<std::size_t>(v)].x());

  std::vector<int> unknown_of(static_cast<std::size_t>(n), -1);
  std::vector<int> unknowns;
  for (int v = 0; v < n; ++v)
    if (on_surface[static_cast<std::size_t>(v)] && fixed[static_cast<std::size_t>(v)] < 0.0) {
      unknown_of[static_cast<std::size_t>(v)] = static_cast<int>(unknowns.size());
      unknowns.push_back(v);
    }
  std::vector<double> value(static_cast<std::size_t>(n), 0.0);
  for (int v = 0; v < n; ++v) value[static_cast<std::size_t>(v)] = std::max(0.0, fixed[static_cast<std::size_t>(v)]);
  if (!unknowns.empty()) {
    const int m = static_cast<int>(unknowns.size());
    std::vector<Eigen::Triplet<double>> entries;
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(m);
    for (int row = 0; row < m; ++row) {
      const int v = unknowns[static_cast<std::size_t>(row)];
      double diagonal = 0.0;
      for (int k = graph.offsets[static_cast<std::size_t>(v)]; k < graph.offsets[static_cast<std::size_t>(v) + 1]; ++k) {
        const int w = graph.neighbours[static_cast<std::size_t>(k)];
        const double weight = 1.0 / std::max(graph.lengths[static_cast<std::size_t>(k)], 1e-9);
        diagonal += weight;
        const int column = unknown_of[static_cast<std::size_t>(w)];
        if (column >= 0)
          entries.emplace_back(row, column, -weight);
        else
          rhs[row] += weight * value[static_cast<std::size_t>(w)];
      }
      entries.emplace_back(row, row, diagonal);
    }
    Eigen::SparseMatrix<double> laplacian(m, m);
    laplacian.setFromTriplets(entries.begin(), entries.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(laplacian);
    const Eigen::VectorXd solution = solver.solve(rhs);
    if (solver.info() != Eigen::Success || !solution.allFinite())
      throw Error("face rig: the jaw weights cannot be solved: part of the surface touches neither a lip contour "
                  "nor the jaw's fixed heights (jaw.fixed_above_y_mm / jaw.rigid_below_y_mm)");
    for (int row = 0; row < m; ++row) value[static_cast<std::size_t>(unknowns[static_cast<std::size_t>(row)])] = std::clamp(solution[row], 0.0, 1.0);
  }
  for (int v = jaw.lower_teeth.first; v < jaw.lower_teeth.first + jaw.lower_teeth.count; ++v) value[static_cast<std::size_t>(v)] = 1.0;
  for (int v = jaw.cavity.first; v < jaw.cavity.first + jaw.cavity.count; ++v)
    value[static_cast<std::size_t>(v)] =
        SmoothStep((jaw.cavity_hinge_y_mm - mesh.vertices[static_cast<std::size_t>(v)].y()) / jaw.cavity_blend_mm + 0.5);
  WeightMap map;
  for (int v = 0; v < n; ++v) {
    const float w = static_cast<float>(value[static_cast<std::size_t>(v)]);
    if (w >= kSmallestWeight) {
      map.vertices.push_back(v);
      map.weights.push_back(w);
    }
  }
  return map;
}

}  // namespace facecap::face
