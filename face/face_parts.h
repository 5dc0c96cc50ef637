#pragma once
// The parts a talking head needs besides its skin, built as simple closed or open shells and
// appended to a FaceMesh (preparation step, face_prepare.h). All sizes in mm, head frame.
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "face/face_mesh.h"
#include "face/face_rig.h"

namespace facecap::face {

// The inner surface of the lips: `rings` rings of new vertices from the mouth-hole boundary
// `mouth_loop` (as BoundaryLoops orients it) toward an end ring at depth `end_z(x)` (x of the end
// vertex), drawn in toward the mouth's centre by `shrink` (share of each point's distance from the
// centre), so it closes into the mouth bowl. Part kLipInner, joined to the skin along the loop.
void AddLipInnerSurface(FaceMesh& mesh, const std::vector<int>& mouth_loop, const std::function<double(double)>& end_z,
                        double shrink, int rings);

// The dark bowl behind the mouth: the back half of an ellipsoid with its open rim in the plane
// z = rim_z, centred at (centre.x, centre.y), semi-axes `semi_axes` (x, y, depth). Part kMouthCavity.
VertexRange AddMouthBowl(FaceMesh& mesh, const Eigen::Vector3d& rim_centre, const Eigen::Vector3d& semi_axes);

struct ToothArch {
  Eigen::Vector3d front_mm;   // middle of the arch's front face, at its top edge (upper) or bottom edge (lower)
  double radius_mm = 22.0;    // of the arch in the x-z plane
  double half_angle_rad = 1.1;
  double height_mm = 8.0;     // downward from front_mm for the upper arch, upward for the lower
  double thickness_mm = 3.0;
  bool upper = true;
};
// A curved slab of teeth; returns its vertices. `front_top` / `front_bottom` get the vertices in
// the middle of the front face at its top and bottom edges (feature points 9.8–9.11).
VertexRange AddToothArch(FaceMesh& mesh, const ToothArch& arch, int& front_top, int& front_bottom);
// Depth of the arch's front face at x (clamped to the arch's ends).
double ToothArchFrontZ(const ToothArch& arch, double x);

// An eyeball of `radius_mm` around `centre` looking along +z: a pupil cap of `pupil_radius_mm`
// (on the sphere) and an iris ring to `iris_radius_mm`, the rest white. `pupil_vertex` gets the
// pole (feature point 3.5 / 3.6).
VertexRange AddEyeball(FaceMesh& mesh, const Eigen::Vector3d& centre, double radius_mm, double iris_radius_mm,
                       double pupil_radius_mm, int& pupil_vertex);

}  // namespace facecap::face
