#pragma once
// Validity checks of a deformed mesh: triangles turned over relative to the neutral face, and
// triangles passing through each other (the lips at full jaw opening).
#include <vector>

#include <Eigen/Core>

#include "face/mesh_topology.h"

namespace facecap::face {

// Triangles (of `subset`, indices into `triangles`) whose normal in `deformed` points against
// their neutral normal, or that collapsed to (almost) no area (< 1e-6 of their neutral area).
int CountInvertedTriangles(const Eigen::Matrix3Xf& neutral, const Eigen::Matrix3Xf& deformed, const Triangles& triangles,
                           const std::vector<int>& subset);

// Pairs of triangles of `subset` that share no vertex and intersect (an edge of one crosses the
// other). Coplanar touching is not counted.
int CountIntersectingPairs(const Eigen::Matrix3Xf& vertices, const Triangles& triangles, const std::vector<int>& subset);

}  // namespace facecap::face
