#pragma once
// Mesh connectivity the face preparation and the rig need: the edge graph with its lengths,
// shortest paths along edges (Dijkstra, the paper's approximation of surface distance), boundary
// loops, and Loop subdivision.
#include <array>
#include <vector>

#include <Eigen/Core>

namespace facecap::face {

using Triangles = std::vector<std::array<int, 3>>;

// Undirected edges of `triangles` in compressed rows: the neighbours of vertex v are
// neighbours[offsets[v] .. offsets[v+1]), sorted, with the edge lengths beside them. Vertices that
// no triangle uses have none.
struct EdgeGraph {
  std::vector<int> offsets;
  std::vector<int> neighbours;
  std::vector<double> lengths;
  int vertex_count() const { return static_cast<int>(offsets.size()) - 1; }
};
EdgeGraph BuildEdgeGraph(const std::vector<Eigen::Vector3d>& vertices, const Triangles& triangles);

// Shortest-path distance along edges from `source` to every vertex (mm); +inf where unreachable.
// Stops expanding beyond `max_distance` (those vertices stay +inf). Deterministic.
std::vector<double> EdgeDistances(const EdgeGraph& graph, int source, double max_distance);

// The vertices of a shortest edge path from `from` to `to` (both included); empty when `to`
// cannot be reached. Deterministic.
std::vector<int> ShortestPath(const EdgeGraph& graph, int from, int to);

// The boundary loops of a triangle set (edges used by exactly one triangle), each as vertices in
// order along the loop, oriented as the triangles see them. Loops are listed by their smallest
// vertex index, each starting there. Throws Error when the boundary is not a set of simple loops.
std::vector<std::vector<int>> BoundaryLoops(const Triangles& triangles);

// One step of Loop subdivision with the usual boundary rules (boundary edges and vertices follow
// the cubic B-spline of the boundary curve, so holes and the rim stay smooth curves). Existing
// vertices keep their indices (moved to their smoothed positions); a new vertex per edge is
// appended in the order edges are first met walking the triangles. Each triangle becomes four,
// in the same order.
void LoopSubdivide(std::vector<Eigen::Vector3d>& vertices, Triangles& triangles);

}  // namespace facecap::face
