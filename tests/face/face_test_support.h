#pragma once
// The shipped face, loaded and rigged once per test binary.
#include <vector>

#include "face/face_deformer.h"
#include "face/face_model.h"

namespace facecap::test {

const face::FaceModel& ShippedFace();
const face::FaceDeformer& ShippedDeformer();
// Triangles of the skin surface (skin and inner lips).
std::vector<int> SurfaceTriangles(const face::FaceMesh& mesh);
// Surface triangles with a corner within the box around the mouth (lips, inner lips).
std::vector<int> MouthTriangles(const face::FaceMesh& mesh, const face::FaceRig& rig);
// A frame with FAP `id` at `value` and every other FAP 0.
face::FapValues OneFap(int id, double value);

}  // namespace facecap::test
