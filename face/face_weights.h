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
  // A map whose skin slides over bone (face_slide.h): per entry the depth (z) moved per unit of
  // the map's displacement along `slide_axis`; empty otherwise.
  std::vector<float> depth;
  int slide_axis = -1;
  float At(int vertex) const;  // 0 where the map has no entry
};

// The feature points the deformation holds, each with the head-frame axes (bit 0 x, 1 y, 2 z)
// along which some FAP there measures it, and shortest-path distances from each over the surface.
struct ConstrainedPoints {
  std::vector<int> vertices;                   // distinct, ascending
  std::vector<unsigned> axes;                  // per vertex: the measured axes
  std::vector<std::vector<double>> distances;  // per constrained vertex, to every mesh vertex
  int IndexOf(int vertex) const;               // -1 when not constrained
};

// The surface (skin and inner lips) edge graph over all mesh vertices.
EdgeGraph SurfaceGraph(const FaceMesh& mesh);

// `axes_of_vertex` maps each constrained vertex to its measured axes; distances are expanded to
// `max_distance_mm`.
ConstrainedPoints ComputeConstrainedPoints(const EdgeGraph& graph, const std::vector<std::pair<int, unsigned>>& axes_of_vertex,
                                           double max_distance_mm);

// The paper's weight around `centre` for a displacement along head axis `axis`: w = exp(−d²/r²)
// with d the edge distance, zero beyond cutoff_radii × r, then made independent: multiplied by
// 1 − exp(−d_q²/s_q²) for every other constrained point q inside that support that some FAP
// measures along `axis` (a hole of radius s_q = min(r, hole_fraction × d(centre, q)) at q), and
// divided by the product's value at the centre. So the map is exactly 1 at its own feature point
// and exactly 0 wherever another FAP would read its displacement. Points no FAP reads along
// `axis` get no hole: pinning them would crease the skin for nothing a FAP can see.
// With `plateau_mm` > 0 the map is 1 out to that distance and falls off beyond it,
// w = exp(−max(0, d − plateau)²/r²): a lip moved as a body (RigFap::plateau_to).
// `held_vertices` (constrained vertices) get a hole too, whether or not a FAP reads them along
// `axis` (RigFap::held_at: the lips' protrusion leaves the lip corners where they are).
WeightMap IndependentSkinMap(const ConstrainedPoints& points, int centre, double radius_mm, const RigSkinning& skinning,
                             int axis, double plateau_mm = 0.0, const std::vector<int>& held_vertices = {});

// Shares out overlap between feature points that lie close together (an inner and an outer lip
// point, a few mm apart, which marker data always moves alike): within each group, where the
// group's representative maps add up to more than 1, every map of the group is divided by that
// sum, so moving the group together moves the skin around it once, not twice. Each map stays 1
// at its own point and 0 at the others (there the sum is exactly that map's 1).
// `group_of_map[m]` is map m's group (-1: none); `representatives` one map per feature point.
void ShareOverlaps(std::vector<WeightMap>& maps, const std::vector<int>& group_of_map, const std::vector<int>& representatives,
                   int vertex_count);

// The mandible's weight per vertex: harmonic on the surface (edge weights 1/length) with the
// rig's fixed values (RigJaw), 1 on the lower teeth, a smooth step across the mouth bowl's hinge;
// the inner lips' surface behind the contours takes its contour's value (0 above the mouth line,
// the lower contour's ramp at the same x below), so it moves down as a sheet.
// Throws Error when a part of the surface touches no fixed value (the system is singular).
// With `carry_lower_lip` false the lower lip is fixed to 0 like the upper one: the weight of
// thrust_jaw, which must not push the lower lip forward (push_b_lip measures that, absolutely).
WeightMap JawWeights(const FaceMesh& mesh, const EdgeGraph& graph, const RigJaw& jaw, bool carry_lower_lip = true);

}  // namespace facecap::face
