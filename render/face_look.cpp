#include "render/face_look.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "core/options.h"

namespace facecap::render {
namespace {

using face::FacePart;

Material Make(Colour colour, double ambient, double diffuse, double specular, double power) {
  return Material{colour, ambient, diffuse, specular, power};
}

double SmoothStep(double edge0, double edge1, double x) {
  const double t = std::clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// Distance from p to segment ab in the x-y plane, and where along it (0 at a, 1 at b) it is nearest.
double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double& t) {
  const Eigen::Vector2d ab = b - a;
  const double length2 = ab.squaredNorm();
  t = length2 > 0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

Eigen::Vector2d Xy(const Eigen::Vector3d& v) { return {v.x(), v.y()}; }

// Signed distance of p to a closed polygon in the x-y plane, positive inside.
double SignedDistance(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& polygon) {
  double nearest = std::numeric_limits<double>::infinity();
  bool inside = false;
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Eigen::Vector2d& a = polygon[j];
    const Eigen::Vector2d& b = polygon[i];
    double t = 0;
    nearest = std::min(nearest, SegmentDistance(p, a, b, t));
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < a.x() + (p.y() - a.y()) / (b.y() - a.y()) * (b.x() - a.x()))
      inside = !inside;
  }
  return inside ? nearest : -nearest;
}

Colour Mix(const Colour& a, const Colour& b, double w) {
  return {a[0] + (b[0] - a[0]) * w, a[1] + (b[1] - a[1]) * w, a[2] + (b[2] - a[2]) * w};
}

std::array<std::uint8_t, 3> Bytes(const Colour& c) {
  std::array<std::uint8_t, 3> out{};
  for (int k = 0; k < 3; ++k) out[k] = static_cast<std::uint8_t>(std::lround(std::clamp(c[k], 0.0, 1.0) * 255.0));
  return out;
}

void CheckColour(const Colour& colour, std::string_view field) {
  for (double c : colour) CheckOption(c >= 0.0 && c <= 1.0, "FaceLook", field, c, "must be in 0..1");
}

}  // namespace

std::array<Material, face::kFacePartCount> FaceLook::DefaultParts() {
  std::array<Material, face::kFacePartCount> parts{};
  parts[static_cast<int>(FacePart::kSkin)] = Make({0.86, 0.66, 0.56}, 0.12, 0.82, 0.12, 18.0);
  // The inner lips' colour deep in the mouth (they start in the lip colour at the contour).
  parts[static_cast<int>(FacePart::kLipInner)] = Make({0.36, 0.13, 0.13}, 0.10, 0.80, 0.20, 25.0);
  parts[static_cast<int>(FacePart::kMouthCavity)] = Make({0.16, 0.05, 0.05}, 0.05, 0.60, 0.0, 1.0);
  parts[static_cast<int>(FacePart::kUpperTeeth)] = Make({0.93, 0.91, 0.84}, 0.15, 0.75, 0.35, 40.0);
  parts[static_cast<int>(FacePart::kLowerTeeth)] = Make({0.90, 0.88, 0.80}, 0.15, 0.75, 0.35, 40.0);
  parts[static_cast<int>(FacePart::kEyeWhite)] = Make({0.94, 0.93, 0.90}, 0.15, 0.75, 0.50, 60.0);
  parts[static_cast<int>(FacePart::kIris)] = Make({0.30, 0.42, 0.52}, 0.10, 0.80, 0.50, 60.0);
  parts[static_cast<int>(FacePart::kPupil)] = Make({0.03, 0.03, 0.03}, 0.05, 0.80, 0.60, 80.0);
  return parts;
}

void FaceLook::Check() const {
  for (int p = 0; p < face::kFacePartCount; ++p) {
    const std::string field = std::string("parts[") + face::ToString(static_cast<FacePart>(p)) + "]";
    const Material& m = parts[static_cast<std::size_t>(p)];
    CheckColour(m.colour, field + ".colour");
    CheckOption(m.ambient >= 0 && m.diffuse >= 0 && m.specular >= 0, "FaceLook", field + ".ambient/diffuse/specular",
                m.ambient + m.diffuse + m.specular, "every term must be >= 0");
    CheckOption(m.specular_power >= 0, "FaceLook", field + ".specular_power", m.specular_power, "must be >= 0");
  }
  CheckColour(lip_colour, "lip_colour");
  CheckColour(brow_colour, "brow_colour");
  CheckColour(background, "background");
  CheckColour(back_face, "back_face");
  CheckOption(lip_blend_mm > 0, "FaceLook", "lip_blend_mm", lip_blend_mm, "must be > 0");
  CheckOption(inner_lip_shade_mm > 0, "FaceLook", "inner_lip_shade_mm", inner_lip_shade_mm, "must be > 0");
  CheckOption(brow_half_width_mm > 0, "FaceLook", "brow_half_width_mm", brow_half_width_mm, "must be > 0");
}

const char* ToString(View view) { return view == View::kFront ? "front" : "three-quarter"; }

bool ViewFromString(std::string_view name, View& view) {
  if (name == "front") view = View::kFront;
  else if (name == "three-quarter") view = View::kThreeQuarter;
  else return false;
  return true;
}

std::vector<std::array<std::uint8_t, 3>> SurfaceColours(const face::FaceMesh& mesh, const face::FaceRig& rig,
                                                        const FaceLook& look) {
  const int n = mesh.vertex_count();
  // A vertex takes the part of the first triangle that uses it, the skin winning over the inner
  // lips where they meet (the contour belongs to the face's surface).
  std::vector<int> part(static_cast<std::size_t>(n), -1);
  for (int t = 0; t < mesh.triangle_count(); ++t)
    for (int v : mesh.triangles[static_cast<std::size_t>(t)]) {
      int& p = part[static_cast<std::size_t>(v)];
      const int candidate = static_cast<int>(mesh.parts[static_cast<std::size_t>(t)]);
      if (p < 0 || candidate == static_cast<int>(FacePart::kSkin)) p = candidate;
    }

  // The vermilion: the outer upper contour (left corner → right) and the lower one back.
  std::vector<Eigen::Vector2d> lips;
  double lip_front_z = std::numeric_limits<double>::infinity();
  for (int v : rig.jaw.upper_lip_outer_contour) lips.push_back(Xy(mesh.vertices[static_cast<std::size_t>(v)]));
  for (auto it = rig.jaw.lower_lip_outer_contour.rbegin(); it != rig.jaw.lower_lip_outer_contour.rend(); ++it)
    lips.push_back(Xy(mesh.vertices[static_cast<std::size_t>(*it)]));
  for (int v : rig.jaw.upper_lip_outer_contour) lip_front_z = std::min(lip_front_z, mesh.vertices[static_cast<std::size_t>(v)].z());
  for (int v : rig.jaw.lower_lip_outer_contour) lip_front_z = std::min(lip_front_z, mesh.vertices[static_cast<std::size_t>(v)].z());

  // Brow strokes inner → middle → outer, where the rig has all three points.
  std::vector<std::array<Eigen::Vector3d, 3>> brows;
  for (const auto& ids : {std::array<const char*, 3>{"4.1", "4.3", "4.5"}, std::array<const char*, 3>{"4.2", "4.4", "4.6"}}) {
    std::array<Eigen::Vector3d, 3> stroke;
    bool complete = true;
    for (int k = 0; k < 3; ++k) {
      const int v = rig.FeaturePointVertex(ids[static_cast<std::size_t>(k)]);
      if (v < 0) complete = false;
      else stroke[static_cast<std::size_t>(k)] = mesh.vertices[static_cast<std::size_t>(v)];
    }
    if (complete) brows.push_back(stroke);
  }

  std::vector<int> inner_contour = rig.jaw.upper_lip_contour;
  inner_contour.insert(inner_contour.end(), rig.jaw.lower_lip_contour.begin(), rig.jaw.lower_lip_contour.end());

  const Colour skin = look.parts[static_cast<int>(FacePart::kSkin)].colour;
  std::vector<std::array<std::uint8_t, 3>> colours(static_cast<std::size_t>(n));
  for (int v = 0; v < n; ++v) {
    const int p = part[static_cast<std::size_t>(v)];
    if (p < 0) {
      colours[static_cast<std::size_t>(v)] = Bytes(skin);
      continue;
    }
    const Eigen::Vector3d& x = mesh.vertices[static_cast<std::size_t>(v)];
    if (p == static_cast<int>(FacePart::kLipInner)) {
      // The inner lips darken with the distance from the lip contour into the mouth, as the
      // mouth's own shadow would: a flat lip colour made the open mouth look like a frame.
      double depth = std::numeric_limits<double>::infinity();
      for (int c : inner_contour) depth = std::min(depth, (mesh.vertices[static_cast<std::size_t>(c)] - x).norm());
      if (inner_contour.empty()) depth = 0;
      const Colour inner = look.parts[static_cast<int>(FacePart::kLipInner)].colour;
      colours[static_cast<std::size_t>(v)] =
          Bytes(Mix(look.lip_colour, inner, SmoothStep(0.0, look.inner_lip_shade_mm, depth)));
      continue;
    }
    if (p != static_cast<int>(FacePart::kSkin)) {
      colours[static_cast<std::size_t>(v)] = Bytes(look.parts[static_cast<std::size_t>(p)].colour);
      continue;
    }
    Colour colour = skin;
    if (lips.size() >= 3 && x.z() > lip_front_z - 10.0) {
      const double w = SmoothStep(-0.5 * look.lip_blend_mm, 0.5 * look.lip_blend_mm, SignedDistance(Xy(x), lips));
      colour = Mix(colour, look.lip_colour, w);
    }
    for (const auto& stroke : brows) {
      if (x.z() < std::min({stroke[0].z(), stroke[1].z(), stroke[2].z()}) - 8.0) continue;
      // Nearest point of the two-segment stroke and how far along it (0 inner, 1 outer) it lies.
      double t0 = 0, t1 = 0;
      const double d0 = SegmentDistance(Xy(x), Xy(stroke[0]), Xy(stroke[1]), t0);
      const double d1 = SegmentDistance(Xy(x), Xy(stroke[1]), Xy(stroke[2]), t1);
      const double d = std::min(d0, d1);
      const double along = d0 <= d1 ? 0.5 * t0 : 0.5 + 0.5 * t1;
      const double half_width = look.brow_half_width_mm * (1.0 - 0.5 * along);
      const double w = 0.85 * (1.0 - SmoothStep(half_width - 1.2, half_width + 1.2, d));
      colour = Mix(colour, look.brow_colour, w);
    }
    colours[static_cast<std::size_t>(v)] = Bytes(colour);
  }
  return colours;
}

}  // namespace facecap::render
