#include "tests/face/face_test_support.h"

#include "tests/test_support.h"

namespace facecap::test {

const face::FaceModel& ShippedFace() {
  static const face::FaceModel model = face::LoadFaceModel(SourceDir() / "data/faces/mediapipe");
  return model;
}

const face::FaceDeformer& ShippedDeformer() {
  static const face::FaceDeformer deformer(ShippedFace().mesh, ShippedFace().rig);
  return deformer;
}

std::vector<int> SurfaceTriangles(const face::FaceMesh& mesh) {
  std::vector<int> subset;
  for (int t = 0; t < mesh.triangle_count(); ++t)
    if (face::IsSurface(mesh.parts[static_cast<std::size_t>(t)])) subset.push_back(t);
  return subset;
}

std::vector<int> MouthTriangles(const face::FaceMesh& mesh, const face::FaceRig& rig) {
  const auto& v = mesh.vertices;
  const Eigen::Vector3d left = v[static_cast<std::size_t>(rig.FeaturePointVertex("8.3"))];
  const Eigen::Vector3d chin = v[static_cast<std::size_t>(rig.FeaturePointVertex("2.10"))];
  const Eigen::Vector3d nose = v[static_cast<std::size_t>(rig.FeaturePointVertex("9.15"))];
  std::vector<int> subset;
  for (int t : SurfaceTriangles(mesh)) {
    bool near = false;
    for (int corner : mesh.triangles[static_cast<std::size_t>(t)]) {
      const Eigen::Vector3d& p = v[static_cast<std::size_t>(corner)];
      near = near || (std::abs(p.x()) < left.x() + 8.0 && p.y() < nose.y() && p.y() > chin.y());
    }
    if (near) subset.push_back(t);
  }
  return subset;
}

face::FapValues OneFap(int id, double value) {
  face::FapValues faps = face::FapValues::Zero();
  faps[id - 1] = value;
  return faps;
}

}  // namespace facecap::test
