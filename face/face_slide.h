#pragma once
// Skin that slides over bone (docs/face-model.md, "Surface slide"): a FAP that moves a point of
// the skin sideways or up and down over the skull, the dental arch or the mandible moves it along
// the face, not through it. MPEG-4 gives such a FAP one direction (x or y); the skin's depth then
// follows the surface: the displacement u is completed by the depth that keeps it in the neutral
// surface's tangent plane, Δz = −(n_x·u_x + n_y·u_y) / n_z, with n the skin's normal. So lip
// corners stretched sideways slide back around the dental arch (with one slope for the whole map,
// RigFap::depth_per_mm: face_deformer.cpp), brows raised slide back over the
// forehead's curve, and a corner pulled down slides forward over the lower lip's bulge. The x and
// y the FAPs ask are kept exactly; only depth, which no sliding FAP reads, is added.
// Internal to the face module; exposed for the deformer and its tests.
#include <vector>

#include <Eigen/Core>

#include "face/face_mesh.h"
#include "face/face_rig.h"
#include "face/face_weights.h"
#include "face/mesh_topology.h"

namespace facecap::face {

// Per vertex the depth a unit displacement along x (row 0) and y (row 1) must take to stay in the
// skin's tangent plane: −n_x / n_z and −n_y / n_z, each limited to ± `max_slope` (a surface
// steeper than that faces sideways: there a point cannot move along x and stay on it). n is the
// area-weighted normal of the skin triangles (not the inner lips, which face into the mouth);
// surface vertices with no skin triangle (the inner lips) take the slope of the nearest skin
// vertex along surface edges, so the inner lip moves in depth with its outer edge. Other
// vertices get 0.
Eigen::Matrix2Xf SurfaceSlopes(const FaceMesh& mesh, const EdgeGraph& graph, double max_slope);

// Fills `map.depth` for a map that moves its vertices along head axis `axis` (0 x, 1 y):
// depth[k] = weights[k] · slope(axis, v) · Π_q (1 − exp(−d_q(v)² / s_q²)), over the constrained
// points q inside the map's support that some FAP reads along z (s_q = min(r, hole_fraction ×
// d(centre, q)), the independence holes' radius): the slide adds no depth where a FAP measures
// depth (push_t_lip at 2.2, push_b_lip at 2.3, thrust_jaw at 2.1), so the FAPs stay independent.
// `held_vertices` (constrained vertices) get such a hole too: the points a FAP carries in depth as
// one body with its own (RigFap::plateau_to, the outer lip midpoints 8.1 / 8.2).
void AddSurfaceSlide(WeightMap& map, const Eigen::Matrix2Xf& slopes, const ConstrainedPoints& points, int centre,
                     double radius_mm, const RigSkinning& skinning, int axis, const std::vector<int>& held_vertices = {});

}  // namespace facecap::face
