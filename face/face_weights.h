#pragma once
// How FaceDeformer derives its weight maps from a mesh and a rig (docs/face-model.md, "Weights").
// Internal to the face module; exposed for the deformer and its tests.
#include <vector>

#include <Eigen/Core>

#include "face/face_mesh.h"
#include "face/face_rig.h"
#include "face/mesh_topology.h"

namespace facecap::face {

// A sparse weight map: weights[k] belongs to vertices[k]; vertices ascending.
struct WeightMap {
  std::vector<int> vertices;
  std::vector<float> weights;
  float At(int vertex) const;  // 0 where the map has no entry
};

// Shortest-path distances from each feature point the deformation constrains, over the surface.
struct ConstrainedPoints {
  std::vector<int> vertices;                   // distinct, ascending
  std::vector<std::vector<double>> distances;  // per constrained vertex, to every mesh vertex
  int IndexOf(int vertex) const;               // -1 when not constrained
};

// The surface (skin and inner lips) edge graph over all mesh vertices.
EdgeGraph SurfaceGraph(const FaceMesh& mesh);

// Distances from every constrained vertex, expanded to `max_distance_mm`.
ConstrainedPoints ComputeConstrainedPoints(const EdgeGraph& graph, std::vector<int> vertices, double max_distance_mm);

// The paper's weight around `centre`: w = exp(−d²/r²) with d the edge distance, zero beyond
// cutoff_radii × r, then made independent: multiplied by 1 − exp(−d_q²/s_q²) for every other
// constrained point q inside that support (a hole of radius s_q = min(r, hole_fraction × d(centre, q))
// at q) and divided by the product's value at the centre, so the map is exactly 1 at its own
// feature point and exactly 0 at every other constrained one.
WeightMap IndependentSkinMap(const ConstrainedPoints& points, int centre, double radius_mm, const RigSkinning& skinning);

// The mandible's weight per vertex: harmonic on the surface (edge weights 1/length) with the
// rig's fixed values (RigJaw), 1 on the lower teeth, a smooth step across the mouth bowl's hinge.
// Throws Error when a part of the surface touches no fixed value (the system is singular).
WeightMap JawWeights(const FaceMesh& mesh, const EdgeGraph& graph, const RigJaw& jaw);

}  // namespace facecap::face
