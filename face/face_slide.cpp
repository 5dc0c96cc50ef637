#include "face/face_slide.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>

#include <Eigen/Geometry>

#include "core/error.h"

namespace facecap::face {

Eigen::Matrix2Xf SurfaceSlopes(const FaceMesh& mesh, const EdgeGraph& graph, double max_slope) {
  const int n = mesh.vertex_count();
  std::vector<Eigen::Vector3d> normal(static_cast<std::size_t>(n), Eigen::Vector3d::Zero());
  for (int t = 0; t < mesh.triangle_count(); ++t) {
    if (mesh.parts[static_cast<std::size_t>(t)] != FacePart::kSkin) continue;
    const auto& tri = mesh.triangles[static_cast<std::size_t>(t)];
    const Eigen::Vector3d& a = mesh.vertices[static_cast<std::size_t>(tri[0])];
    // Counter-clockwise seen from outside: the cross product points out, its length twice the area.
    const Eigen::Vector3d area_normal =
        (mesh.vertices[static_cast<std::size_t>(tri[1])] - a).cross(mesh.vertices[static_cast<std::size_t>(tri[2])] - a);
    for (int corner : tri) normal[static_cast<std::size_t>(corner)] += area_normal;
  }
  Eigen::Matrix2Xf slopes = Eigen::Matrix2Xf::Zero(2, n);
  std::vector<bool> known(static_cast<std::size_t>(n), false);
  std::deque<int> queue;
  for (int v = 0; v < n; ++v) {
    const Eigen::Vector3d& m = normal[static_cast<std::size_t>(v)];
    if (m.squaredNorm() == 0.0) continue;
    const Eigen::Vector3d u = m.normalized();
    const double nz = std::max(u.z(), 1e-6);
    for (int axis = 0; axis < 2; ++axis) slopes(axis, v) = static_cast<float>(std::clamp(-u[axis] / nz, -max_slope, max_slope));
    known[static_cast<std::size_t>(v)] = true;
    queue.push_back(v);
  }
  // Breadth-first over surface edges: each inner-lip vertex takes its nearest skin vertex's slope
  // (by edge count, ties to the first reached: deterministic).
  while (!queue.empty()) {
    const int v = queue.front();
    queue.pop_front();
    for (int k = graph.offsets[static_cast<std::size_t>(v)]; k < graph.offsets[static_cast<std::size_t>(v) + 1]; ++k) {
      const int w = graph.neighbours[static_cast<std::size_t>(k)];
      if (known[static_cast<std::size_t>(w)]) continue;
      known[static_cast<std::size_t>(w)] = true;
      slopes.col(w) = slopes.col(v);
      queue.push_back(w);
    }
  }
  return slopes;
}

void AddSurfaceSlide(WeightMap& map, const Eigen::Matrix2Xf& slopes, const ConstrainedPoints& points, int centre,
                     double radius_mm, const RigSkinning& skinning, int axis, const std::vector<int>& held_vertices) {
  FACECAP_CHECK(axis == 0 || axis == 1);
  const int centre_index = points.IndexOf(centre);
  FACECAP_CHECK(centre_index >= 0);
  const std::vector<double>& own = points.distances[static_cast<std::size_t>(centre_index)];
  const double support = skinning.cutoff_radii * radius_mm;
  struct Hole {
    const std::vector<double>* distance;
    double inverse_s2;
  };
  std::vector<Hole> holes;
  for (std::size_t q = 0; q < points.vertices.size(); ++q) {
    const bool held = std::find(held_vertices.begin(), held_vertices.end(), points.vertices[q]) != held_vertices.end();
    if (!(points.axes[q] >> 2 & 1u) && !held) continue;  // no FAP reads its depth
    const double d = own[static_cast<std::size_t>(points.vertices[q])];
    if (!(d < support) || d <= 0.0) continue;
    // A sliding FAP's own point is never one whose depth a FAP reads (rig check), so d > 0.
    const double s = std::min(radius_mm, skinning.hole_fraction * d);
    holes.push_back({&points.distances[q], 1.0 / (s * s)});
  }
  map.slide_axis = axis;
  map.depth.resize(map.vertices.size());
  for (std::size_t k = 0; k < map.vertices.size(); ++k) {
    const int v = map.vertices[k];
    double freedom = 1.0;
    for (const Hole& hole : holes) {
      const double dq = (*hole.distance)[static_cast<std::size_t>(v)];
      if (dq < std::numeric_limits<double>::infinity()) freedom *= 1.0 - std::exp(-dq * dq * hole.inverse_s2);
    }
    map.depth[k] = static_cast<float>(map.weights[k] * slopes(axis, v) * freedom);
  }
}

}  // namespace facecap::face
