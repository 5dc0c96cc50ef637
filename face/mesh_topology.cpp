#include "face/mesh_topology.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <queue>
#include <utility>

#include "core/error.h"

namespace facecap::face {
namespace {

using Edge = std::pair<int, int>;  // (smaller, larger)
Edge MakeEdge(int a, int b) { return a < b ? Edge{a, b} : Edge{b, a}; }

}  // namespace

EdgeGraph BuildEdgeGraph(const std::vector<Eigen::Vector3d>& vertices, const Triangles& triangles) {
  const int n = static_cast<int>(vertices.size());
  std::vector<std::vector<int>> adjacent(static_cast<std::size_t>(n));
  for (const auto& tri : triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = tri[static_cast<std::size_t>(k)], b = tri[static_cast<std::size_t>((k + 1) % 3)];
      adjacent[static_cast<std::size_t>(a)].push_back(b);
      adjacent[static_cast<std::size_t>(b)].push_back(a);
    }
  EdgeGraph graph;
  graph.offsets.assign(static_cast<std::size_t>(n) + 1, 0);
  for (int v = 0; v < n; ++v) {
    auto& list = adjacent[static_cast<std::size_t>(v)];
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
    graph.offsets[static_cast<std::size_t>(v) + 1] = graph.offsets[static_cast<std::size_t>(v)] + static_cast<int>(list.size());
    for (int w : list) {
      graph.neighbours.push_back(w);
      graph.lengths.push_back((vertices[static_cast<std::size_t>(v)] - vertices[static_cast<std::size_t>(w)]).norm());
    }
  }
  return graph;
}

std::vector<double> EdgeDistances(const EdgeGraph& graph, int source, double max_distance) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> distance(static_cast<std::size_t>(graph.vertex_count()), inf);
  using Item = std::pair<double, int>;
  // Ties are broken by vertex index (pair ordering), so the result never depends on the heap.
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  distance[static_cast<std::size_t>(source)] = 0.0;
  queue.push({0.0, source});
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > distance[static_cast<std::size_t>(v)]) continue;
    for (int k = graph.offsets[static_cast<std::size_t>(v)]; k < graph.offsets[static_cast<std::size_t>(v) + 1]; ++k) {
      const int w = graph.neighbours[static_cast<std::size_t>(k)];
      const double candidate = d + graph.lengths[static_cast<std::size_t>(k)];
      if (candidate < distance[static_cast<std::size_t>(w)] && candidate <= max_distance) {
        distance[static_cast<std::size_t>(w)] = candidate;
        queue.push({candidate, w});
      }
    }
  }
  return distance;
}

std::vector<int> ShortestPath(const EdgeGraph& graph, int from, int to) {
  const std::vector<double> distance = EdgeDistances(graph, to, std::numeric_limits<double>::infinity());
  if (!(distance[static_cast<std::size_t>(from)] < std::numeric_limits<double>::infinity())) return {};
  // Walk downhill from `from`: each step to the neighbour through which the distance to `to` is
  // shortest (lowest index on ties).
  std::vector<int> path{from};
  int v = from;
  while (v != to) {
    int next = -1;
    double best = std::numeric_limits<double>::infinity();
    for (int k = graph.offsets[static_cast<std::size_t>(v)]; k < graph.offsets[static_cast<std::size_t>(v) + 1]; ++k) {
      const int w = graph.neighbours[static_cast<std::size_t>(k)];
      const double through = graph.lengths[static_cast<std::size_t>(k)] + distance[static_cast<std::size_t>(w)];
      if (through < best) best = through, next = w;
    }
    path.push_back(next);
    v = next;
  }
  return path;
}

std::vector<std::vector<int>> BoundaryLoops(const Triangles& triangles) {
  std::map<Edge, int> uses;
  for (const auto& tri : triangles)
    for (int k = 0; k < 3; ++k) ++uses[MakeEdge(tri[static_cast<std::size_t>(k)], tri[static_cast<std::size_t>((k + 1) % 3)])];
  // Directed boundary edges as the triangles run them: next[a] = b.
  std::map<int, int> next;
  for (const auto& tri : triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = tri[static_cast<std::size_t>(k)], b = tri[static_cast<std::size_t>((k + 1) % 3)];
      if (uses[MakeEdge(a, b)] != 1) continue;
      if (!next.emplace(a, b).second)
        throw Error("mesh boundary is not a set of simple loops: vertex " + std::to_string(a) +
                    " starts two boundary edges");
    }
  std::vector<std::vector<int>> loops;
  while (!next.empty()) {
    const int start = next.begin()->first;  // the smallest remaining boundary vertex
    std::vector<int> loop;
    int v = start;
    do {
      const auto it = next.find(v);
      if (it == next.end())
        throw Error("mesh boundary is not a set of simple loops: the loop through vertex " + std::to_string(start) +
                    " does not close");
      loop.push_back(v);
      v = it->second;
      next.erase(it);
    } while (v != start);
    loops.push_back(std::move(loop));
  }
  return loops;
}

void LoopSubdivide(std::vector<Eigen::Vector3d>& vertices, Triangles& triangles) {
  const int n = static_cast<int>(vertices.size());
  // Edge → new vertex index, and each edge's opposite corners (one for boundary edges).
  std::map<Edge, int> edge_vertex;
  std::map<Edge, std::vector<int>> opposite;
  std::vector<Edge> edges_in_order;
  for (const auto& tri : triangles)
    for (int k = 0; k < 3; ++k) {
      const Edge edge = MakeEdge(tri[static_cast<std::size_t>(k)], tri[static_cast<std::size_t>((k + 1) % 3)]);
      opposite[edge].push_back(tri[static_cast<std::size_t>((k + 2) % 3)]);
      if (edge_vertex.emplace(edge, n + static_cast<int>(edges_in_order.size())).second) edges_in_order.push_back(edge);
    }
  // Neighbours and boundary neighbours of the old vertices.
  std::vector<std::vector<int>> ring(static_cast<std::size_t>(n)), boundary_ring(static_cast<std::size_t>(n));
  for (const Edge& edge : edges_in_order) {
    ring[static_cast<std::size_t>(edge.first)].push_back(edge.second);
    ring[static_cast<std::size_t>(edge.second)].push_back(edge.first);
    if (opposite[edge].size() == 1) {
      boundary_ring[static_cast<std::size_t>(edge.first)].push_back(edge.second);
      boundary_ring[static_cast<std::size_t>(edge.second)].push_back(edge.first);
    }
  }
  std::vector<Eigen::Vector3d> result(static_cast<std::size_t>(n) + edges_in_order.size());
  for (int v = 0; v < n; ++v) {
    const auto vi = static_cast<std::size_t>(v);
    const Eigen::Vector3d& p = vertices[vi];
    if (ring[vi].empty()) {
      result[vi] = p;
    } else if (!boundary_ring[vi].empty()) {
      // Boundary vertex: 3/4 itself + 1/8 each boundary neighbour (a corner of two boundary curves,
      // with more than two, stays put).
      result[vi] = boundary_ring[vi].size() == 2
                       ? Eigen::Vector3d(0.75 * p + 0.125 * (vertices[static_cast<std::size_t>(boundary_ring[vi][0])] +
                                                              vertices[static_cast<std::size_t>(boundary_ring[vi][1])]))
                       : p;
    } else {
      const double k = static_cast<double>(ring[vi].size());
      const double beta = ring[vi].size() == 3 ? 3.0 / 16.0 : 3.0 / (8.0 * k);
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int w : ring[vi]) sum += vertices[static_cast<std::size_t>(w)];
      result[vi] = (1.0 - k * beta) * p + beta * sum;
    }
  }
  for (std::size_t e = 0; e < edges_in_order.size(); ++e) {
    const Edge& edge = edges_in_order[e];
    const Eigen::Vector3d& a = vertices[static_cast<std::size_t>(edge.first)];
    const Eigen::Vector3d& b = vertices[static_cast<std::size_t>(edge.second)];
    const auto& opposite_corners = opposite[edge];
    result[static_cast<std::size_t>(n) + e] =
        opposite_corners.size() == 2
            ? Eigen::Vector3d(0.375 * (a + b) + 0.125 * (vertices[static_cast<std::size_t>(opposite_corners[0])] +
                                                         vertices[static_cast<std::size_t>(opposite_corners[1])]))
            : Eigen::Vector3d(0.5 * (a + b));
  }
  Triangles refined;
  refined.reserve(triangles.size() * 4);
  for (const auto& tri : triangles) {
    const int a = tri[0], b = tri[1], c = tri[2];
    const int ab = edge_vertex[MakeEdge(a, b)], bc = edge_vertex[MakeEdge(b, c)], ca = edge_vertex[MakeEdge(c, a)];
    refined.push_back({a, ab, ca});
    refined.push_back({ab, b, bc});
    refined.push_back({ca, bc, c});
    refined.push_back({ab, bc, ca});
  }
  vertices = std::move(result);
  triangles = std::move(refined);
}

}  // namespace facecap::face
