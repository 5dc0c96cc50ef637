#include "face/mesh_checks.h"

#include <algorithm>

#include <Eigen/Geometry>

namespace facecap::face {
namespace {

Eigen::Vector3d Corner(const Eigen::Matrix3Xf& v, int index) { return v.col(index).cast<double>(); }

Eigen::Vector3d Normal(const Eigen::Matrix3Xf& v, const std::array<int, 3>& t) {
  return (Corner(v, t[1]) - Corner(v, t[0])).cross(Corner(v, t[2]) - Corner(v, t[0]));
}

// Whether segment p–q crosses triangle a b c (touching counts; a segment in the plane does not).
bool SegmentCrosses(const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                    const Eigen::Vector3d& c) {
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const double dp = n.dot(p - a), dq = n.dot(q - a);
  if ((dp > 0 && dq > 0) || (dp < 0 && dq < 0) || dp == dq) return false;
  const Eigen::Vector3d x = p + (dp / (dp - dq)) * (q - p);
  return n.dot((b - a).cross(x - a)) >= 0 && n.dot((c - b).cross(x - b)) >= 0 && n.dot((a - c).cross(x - c)) >= 0;
}

}  // namespace

int CountInvertedTriangles(const Eigen::Matrix3Xf& neutral, const Eigen::Matrix3Xf& deformed, const Triangles& triangles,
                           const std::vector<int>& subset) {
  int count = 0;
  for (int t : subset) {
    const auto& tri = triangles[static_cast<std::size_t>(t)];
    const Eigen::Vector3d before = Normal(neutral, tri), after = Normal(deformed, tri);
    if (before.dot(after) <= 1e-6 * before.squaredNorm()) ++count;
  }
  return count;
}

int CountIntersectingPairs(const Eigen::Matrix3Xf& vertices, const Triangles& triangles, const std::vector<int>& subset) {
  struct Box {
    Eigen::Vector3d low, high;
  };
  std::vector<Box> boxes;
  for (int t : subset) {
    const auto& tri = triangles[static_cast<std::size_t>(t)];
    Box box{Corner(vertices, tri[0]), Corner(vertices, tri[0])};
    for (int k = 1; k < 3; ++k) box.low = box.low.cwiseMin(Corner(vertices, tri[static_cast<std::size_t>(k)])),
                                box.high = box.high.cwiseMax(Corner(vertices, tri[static_cast<std::size_t>(k)]));
    boxes.push_back(box);
  }
  int count = 0;
  for (std::size_t i = 0; i < subset.size(); ++i) {
    const auto& a = triangles[static_cast<std::size_t>(subset[i])];
    for (std::size_t j = i + 1; j < subset.size(); ++j) {
      if ((boxes[i].low.array() > boxes[j].high.array()).any() || (boxes[j].low.array() > boxes[i].high.array()).any()) continue;
      const auto& b = triangles[static_cast<std::size_t>(subset[j])];
      bool shared = false;
      for (int u : a)
        for (int w : b) shared = shared || u == w;
      if (shared) continue;
      bool hit = false;
      for (int k = 0; k < 3 && !hit; ++k) {
        const auto k0 = static_cast<std::size_t>(k), k1 = static_cast<std::size_t>((k + 1) % 3);
        hit = SegmentCrosses(Corner(vertices, a[k0]), Corner(vertices, a[k1]), Corner(vertices, b[0]), Corner(vertices, b[1]),
                             Corner(vertices, b[2])) ||
              SegmentCrosses(Corner(vertices, b[k0]), Corner(vertices, b[k1]), Corner(vertices, a[0]), Corner(vertices, a[1]),
                             Corner(vertices, a[2]));
      }
      count += hit ? 1 : 0;
    }
  }
  return count;
}

}  // namespace facecap::face
