#include "render/vertex_normals.h"

#include <Eigen/Geometry>

namespace facecap::render {

void ComputeVertexNormals(const Eigen::Matrix3Xf& vertices, const std::vector<std::array<int, 3>>& triangles,
                          Eigen::Matrix3Xf& normals) {
  normals.resize(3, vertices.cols());
  normals.setZero();
  for (const auto& t : triangles) {
    const Eigen::Vector3f a = vertices.col(t[0]);
    const Eigen::Vector3f n = (vertices.col(t[1]) - a).cross(vertices.col(t[2]) - a);
    normals.col(t[0]) += n;
    normals.col(t[1]) += n;
    normals.col(t[2]) += n;
  }
  for (Eigen::Index v = 0; v < normals.cols(); ++v) {
    const float length = normals.col(v).norm();
    if (length > 0.0f) normals.col(v) /= length;
    else normals.col(v) = Eigen::Vector3f::UnitZ();
  }
}

}  // namespace facecap::render
