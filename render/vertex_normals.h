#pragma once
// Smooth vertex normals of a deformed face, recomputed every frame: the sum of the normals of the
// triangles around a vertex weighted by their areas (the unnormalised cross product), then
// normalised. Shading follows the deformation, so a smile's creases and an open jaw light right.
#include <array>
#include <vector>

#include <Eigen/Core>

namespace facecap::render {

// `normals` is resized to 3 × vertices.cols(). A vertex no triangle uses gets (0, 0, 1).
// Allocation-free once sized.
void ComputeVertexNormals(const Eigen::Matrix3Xf& vertices, const std::vector<std::array<int, 3>>& triangles,
                          Eigen::Matrix3Xf& normals);

}  // namespace facecap::render
