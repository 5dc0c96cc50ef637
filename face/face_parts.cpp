#include "face/face_parts.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace facecap::face {
namespace {

constexpr int kAzimuthSegments = 24;

// Quad (a, b, c, d) counter-clockwise as two triangles.
void AddQuad(FaceMesh& mesh, int a, int b, int c, int d, FacePart part) {
  mesh.AddTriangle(a, b, c, part);
  mesh.AddTriangle(a, c, d, part);
}

int AddVertex(FaceMesh& mesh, const Eigen::Vector3d& p) {
  mesh.vertices.push_back(p);
  return mesh.vertex_count() - 1;
}

}  // namespace

void AddLipInnerSurface(FaceMesh& mesh, const std::vector<int>& mouth_loop, const std::function<double(double)>& end_z,
                        double shrink, int rings) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int v : mouth_loop) centre += mesh.vertices[static_cast<std::size_t>(v)];
  centre /= static_cast<double>(mouth_loop.size());
  const std::size_t n = mouth_loop.size();
  std::vector<int> previous = mouth_loop;
  for (int ring = 1; ring <= rings; ++ring) {
    const double t = static_cast<double>(ring) / rings;
    std::vector<int> current(n);
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d& p = mesh.vertices[static_cast<std::size_t>(mouth_loop[k])];
      Eigen::Vector3d end = centre + (1.0 - shrink) * (p - centre);
      end.z() = end_z(end.x());
      current[k] = AddVertex(mesh, (1.0 - t) * p + t * end);
    }
    // The skin runs each boundary edge a → b; the strip uses it b → a, so orientations agree.
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t next = (k + 1) % n;
      mesh.AddTriangle(previous[next], previous[k], current[k], FacePart::kLipInner);
      mesh.AddTriangle(previous[next], current[k], current[next], FacePart::kLipInner);
    }
    previous = std::move(current);
  }
}

double ToothArchFrontZ(const ToothArch& arch, double x) {
  const double half_width = arch.radius_mm * std::sin(arch.half_angle_rad);
  const double clamped = std::clamp(x, -half_width, half_width);
  return arch.front_mm.z() - arch.radius_mm + std::sqrt(arch.radius_mm * arch.radius_mm - clamped * clamped);
}

VertexRange AddMouthBowl(FaceMesh& mesh, const Eigen::Vector3d& rim_centre, const Eigen::Vector3d& semi_axes) {
  constexpr int kRings = 8;
  VertexRange range{mesh.vertex_count(), 0};
  // The deepest point, then rings of growing polar angle up to the rim (π/2).
  const int bottom = AddVertex(mesh, rim_centre - Eigen::Vector3d(0, 0, semi_axes.z()));
  std::vector<std::vector<int>> rings;
  for (int r = 1; r <= kRings; ++r) {
    const double polar = 0.5 * std::numbers::pi * r / kRings;
    std::vector<int> ring;
    for (int a = 0; a < kAzimuthSegments; ++a) {
      const double azimuth = 2.0 * std::numbers::pi * a / kAzimuthSegments;
      ring.push_back(AddVertex(mesh, rim_centre + Eigen::Vector3d(semi_axes.x() * std::sin(polar) * std::cos(azimuth),
                                                                  semi_axes.y() * std::sin(polar) * std::sin(azimuth),
                                                                  -semi_axes.z() * std::cos(polar))));
    }
    rings.push_back(std::move(ring));
  }
  // Faces look into the bowl (toward +z, where the mouth is).
  for (int a = 0; a < kAzimuthSegments; ++a) {
    const int b = (a + 1) % kAzimuthSegments;
    mesh.AddTriangle(bottom, rings[0][static_cast<std::size_t>(a)], rings[0][static_cast<std::size_t>(b)], FacePart::kMouthCavity);
    for (std::size_t r = 0; r + 1 < rings.size(); ++r)
      AddQuad(mesh, rings[r][static_cast<std::size_t>(a)], rings[r + 1][static_cast<std::size_t>(a)],
              rings[r + 1][static_cast<std::size_t>(b)], rings[r][static_cast<std::size_t>(b)], FacePart::kMouthCavity);
  }
  range.count = mesh.vertex_count() - range.first;
  return range;
}

VertexRange AddToothArch(FaceMesh& mesh, const ToothArch& arch, int& front_top, int& front_bottom) {
  constexpr int kStations = 16;  // even, so one station sits at the arch's middle
  const FacePart part = arch.upper ? FacePart::kUpperTeeth : FacePart::kLowerTeeth;
  VertexRange range{mesh.vertex_count(), 0};
  const double top_y = arch.upper ? arch.front_mm.y() : arch.front_mm.y() + arch.height_mm;
  const double bottom_y = top_y - arch.height_mm;
  const Eigen::Vector3d centre = arch.front_mm - Eigen::Vector3d(0, 0, arch.radius_mm);
  // Per station: outer top, outer bottom, inner bottom, inner top.
  std::vector<std::array<int, 4>> stations;
  for (int s = 0; s <= kStations; ++s) {
    const double angle = -arch.half_angle_rad + 2.0 * arch.half_angle_rad * s / kStations;
    const Eigen::Vector3d outward(std::sin(angle), 0, std::cos(angle));
    const Eigen::Vector3d outer = centre + arch.radius_mm * outward;
    const Eigen::Vector3d inner = centre + (arch.radius_mm - arch.thickness_mm) * outward;
    stations.push_back({AddVertex(mesh, {outer.x(), top_y, outer.z()}), AddVertex(mesh, {outer.x(), bottom_y, outer.z()}),
                        AddVertex(mesh, {inner.x(), bottom_y, inner.z()}), AddVertex(mesh, {inner.x(), top_y, inner.z()})});
  }
  front_top = stations[kStations / 2][0];
  front_bottom = stations[kStations / 2][1];
  for (std::size_t s = 0; s + 1 < stations.size(); ++s) {
    const auto& a = stations[s];
    const auto& b = stations[s + 1];
    // Around the slab's cross-section: outer face, bottom, inner face, top (outward normals).
    for (int k = 0; k < 4; ++k) {
      const auto k0 = static_cast<std::size_t>(k), k1 = static_cast<std::size_t>((k + 1) % 4);
      AddQuad(mesh, a[k0], a[k1], b[k1], b[k0], part);
    }
  }
  const auto& first = stations.front();
  const auto& last = stations.back();
  AddQuad(mesh, first[0], first[3], first[2], first[1], part);
  AddQuad(mesh, last[0], last[1], last[2], last[3], part);
  range.count = mesh.vertex_count() - range.first;
  return range;
}

VertexRange AddEyeball(FaceMesh& mesh, const Eigen::Vector3d& centre, double radius_mm, double iris_radius_mm,
                       double pupil_radius_mm, int& pupil_vertex) {
  VertexRange range{mesh.vertex_count(), 0};
  // Polar angles from the gaze direction: the pupil and iris edges are rings of their own, so the
  // parts have clean borders; the white is split evenly.
  const double pupil_angle = std::asin(pupil_radius_mm / radius_mm);
  const double iris_angle = std::asin(iris_radius_mm / radius_mm);
  std::vector<double> polar{pupil_angle, 0.5 * (pupil_angle + iris_angle), iris_angle};
  constexpr int kWhiteRings = 12;
  for (int r = 1; r < kWhiteRings; ++r) polar.push_back(iris_angle + (std::numbers::pi - iris_angle) * r / kWhiteRings);
  pupil_vertex = AddVertex(mesh, centre + Eigen::Vector3d(0, 0, radius_mm));
  std::vector<std::vector<int>> rings;
  for (double angle : polar) {
    std::vector<int> ring;
    for (int a = 0; a < kAzimuthSegments; ++a) {
      const double azimuth = 2.0 * std::numbers::pi * a / kAzimuthSegments;
      ring.push_back(AddVertex(mesh, centre + radius_mm * Eigen::Vector3d(std::sin(angle) * std::cos(azimuth),
                                                                          std::sin(angle) * std::sin(azimuth),
                                                                          std::cos(angle))));
    }
    rings.push_back(std::move(ring));
  }
  const int back = AddVertex(mesh, centre - Eigen::Vector3d(0, 0, radius_mm));
  auto part_of_ring = [&](std::size_t outer_ring) {
    return outer_ring == 0 ? FacePart::kPupil : outer_ring <= 2 ? FacePart::kIris : FacePart::kEyeWhite;
  };
  for (int a = 0; a < kAzimuthSegments; ++a) {
    const auto a0 = static_cast<std::size_t>(a), a1 = static_cast<std::size_t>((a + 1) % kAzimuthSegments);
    mesh.AddTriangle(pupil_vertex, rings[0][a0], rings[0][a1], FacePart::kPupil);
    for (std::size_t r = 0; r + 1 < rings.size(); ++r)
      AddQuad(mesh, rings[r][a0], rings[r + 1][a0], rings[r + 1][a1], rings[r][a1], part_of_ring(r + 1));
    mesh.AddTriangle(back, rings.back()[a1], rings.back()[a0], FacePart::kEyeWhite);
  }
  range.count = mesh.vertex_count() - range.first;
  return range;
}

}  // namespace facecap::face
