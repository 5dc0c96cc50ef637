#include "face/face_landmarks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "core/error.h"
#include "face/mesh_topology.h"

namespace facecap::face::mediapipe {
namespace {

void Expect(bool ok, const std::string& what) {
  if (!ok) throw Error("canonical face landmark check failed: " + what + " (is this MediaPipe's canonical_face_model.obj?)");
}

}  // namespace

void CheckLandmarks(const FaceMesh& source) {
  const auto& v = source.vertices;
  auto at = [&](int i) { return v[static_cast<std::size_t>(i)]; };
  for (int left : {kLeftLipCorner, kLeftInnerCorner, 263, 362, kLeftUpperLid, kLeftLowerLid, kLeftAla, kLeftOval, 300, 336})
    Expect(at(left).x() > 0.5, "landmark " + std::to_string(left) + " lies on the face's left (+x)");
  for (int right : {kRightLipCorner, kRightInnerCorner, 33, 133, kRightUpperLid, kRightLowerLid, kRightAla, kRightOval, 70, 107})
    Expect(at(right).x() < -0.5, "landmark " + std::to_string(right) + " lies on the face's right (-x)");
  for (int middle : {kUpperLipInnerMiddle, kLowerLipInnerMiddle, kUpperLipOuterMiddle, kLowerLipOuterMiddle, kChin, kForeheadTop})
    Expect(at(middle).x() == 0.0, "landmark " + std::to_string(middle) + " lies on the midline");
  Expect(at(kUpperLipOuterMiddle).y() > at(kUpperLipInnerMiddle).y() && at(kUpperLipInnerMiddle).y() > at(kLowerLipInnerMiddle).y() &&
             at(kLowerLipInnerMiddle).y() > at(kLowerLipOuterMiddle).y(),
         "lip middles run 0 (outer upper) > 13 (inner upper) > 14 (inner lower) > 17 (outer lower) from top to bottom");
  double lowest = std::numeric_limits<double>::infinity(), highest = -lowest;
  for (const auto& p : v) lowest = std::min(lowest, p.y()), highest = std::max(highest, p.y());
  Expect(at(kChin).y() == lowest, "landmark 152 (chin) is the lowest vertex");
  Expect(at(kForeheadTop).y() == highest, "landmark 10 (forehead) is the highest vertex");
  Expect(at(kLeftUpperLid).y() > at(kLeftLowerLid).y() && at(kRightUpperLid).y() > at(kRightLowerLid).y(),
         "upper lids 386 / 159 lie above lower lids 374 / 145");
  Expect(at(263).x() > at(kLeftUpperLid).x() && at(kLeftUpperLid).x() > at(362).x(),
         "the left eye runs 263 (outer) → 386 (lid middle) → 362 (inner)");
  Expect(at(33).x() < at(kRightUpperLid).x() && at(kRightUpperLid).x() < at(133).x(),
         "the right eye runs 33 (outer) → 159 (lid middle) → 133 (inner)");
  Expect(at(kLeftLipCorner).x() > at(kLeftInnerCorner).x(), "the outer lip corner 291 lies outside the inner corner 308");
  for (const auto& [top, bottom] : {std::pair{kLeftBrowTop, kLeftBrowBottom}, std::pair{kRightBrowTop, kRightBrowBottom}}) {
    double top_y = 0, bottom_y = 0;
    for (int i = 0; i < 5; ++i) top_y += at(top[static_cast<std::size_t>(i)]).y(), bottom_y += at(bottom[static_cast<std::size_t>(i)]).y();
    Expect(top_y > bottom_y && bottom_y / 5 > at(kLeftUpperLid).y(), "brow edges lie above the eyes, upper above lower");
    Expect(std::abs(at(top[0]).x()) > std::abs(at(top[4]).x()), "brow edges start at their outer end");
  }
  // The contours must be edge paths of the mesh.
  const EdgeGraph graph = BuildEdgeGraph(v, source.triangles);
  auto is_edge = [&](int a, int b) {
    const auto begin = graph.neighbours.begin() + graph.offsets[static_cast<std::size_t>(a)];
    const auto end = graph.neighbours.begin() + graph.offsets[static_cast<std::size_t>(a) + 1];
    return std::binary_search(begin, end, b);
  };
  auto check_path = [&](const auto& path, bool closed, const std::string& name) {
    for (std::size_t k = 0; k + 1 < path.size() + (closed ? 1 : 0); ++k)
      Expect(is_edge(path[k], path[(k + 1) % path.size()]),
             name + ": " + std::to_string(path[k]) + "–" + std::to_string(path[(k + 1) % path.size()]) + " is an edge");
  };
  check_path(kInnerUpperLip, false, "inner upper lip");
  check_path(kInnerLowerLip, false, "inner lower lip");
  check_path(kOuterUpperLip, false, "outer upper lip");
  check_path(kOuterLowerLip, false, "outer lower lip");
  check_path(kRightEyeMargin, true, "right lid margin");
  check_path(kLeftEyeMargin, true, "left lid margin");
}

}  // namespace facecap::face::mediapipe

namespace facecap::face {
namespace {

namespace mp = mediapipe;

class Rules {
 public:
  explicit Rules(const FeaturePointSite& site) : site_(site), mesh_(*site.mesh) {
    skin_.assign(static_cast<std::size_t>(mesh_.vertex_count()), false);
    for (int t = 0; t < mesh_.triangle_count(); ++t)
      if (mesh_.parts[static_cast<std::size_t>(t)] == FacePart::kSkin)
        for (int v : mesh_.triangles[static_cast<std::size_t>(t)]) skin_[static_cast<std::size_t>(v)] = true;
  }

  const Eigen::Vector3d& P(int v) const { return mesh_.vertices[static_cast<std::size_t>(v)]; }
  double X(int v) const { return P(v).x(); }
  double Y(int v) const { return P(v).y(); }

  // The skin seen from the front at (x, y): the most forward skin vertex within 3 mm in x-y, or
  // the nearest in x-y when none is that close.
  int FrontAt(double x, double y) const {
    int best = -1, nearest = -1;
    double best_z = -std::numeric_limits<double>::infinity(), nearest_d2 = std::numeric_limits<double>::infinity();
    for (int v = 0; v < mesh_.vertex_count(); ++v) {
      if (!skin_[static_cast<std::size_t>(v)]) continue;
      const double d2 = (P(v).x() - x) * (P(v).x() - x) + (P(v).y() - y) * (P(v).y() - y);
      if (d2 <= 9.0 && P(v).z() > best_z) best = v, best_z = P(v).z();
      if (d2 < nearest_d2) nearest = v, nearest_d2 = d2;
    }
    return best >= 0 ? best : nearest;
  }
  int NearestSkin(const Eigen::Vector3d& p) const {
    int nearest = -1;
    double best = std::numeric_limits<double>::infinity();
    for (int v = 0; v < mesh_.vertex_count(); ++v)
      if (skin_[static_cast<std::size_t>(v)] && (P(v) - p).squaredNorm() < best) nearest = v, best = (P(v) - p).squaredNorm();
    return nearest;
  }
  // The vertex of an edge path nearest to half its length.
  int HalfWay(const std::vector<int>& path) const {
    std::vector<double> length{0.0};
    for (std::size_t k = 1; k < path.size(); ++k) length.push_back(length.back() + (P(path[k]) - P(path[k - 1])).norm());
    int best = path.front();
    double best_gap = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < path.size(); ++k)
      if (std::abs(length[k] - 0.5 * length.back()) < best_gap) best = path[k], best_gap = std::abs(length[k] - 0.5 * length.back());
    return best;
  }
  // The skin vertex nearest to the point at half the length of the polyline through `landmarks`.
  int PolylineHalfWay(const std::vector<int>& landmarks) const {
    double total = 0.0;
    for (std::size_t k = 1; k < landmarks.size(); ++k) total += (P(landmarks[k]) - P(landmarks[k - 1])).norm();
    double walked = 0.0;
    for (std::size_t k = 1; k < landmarks.size(); ++k) {
      const double step = (P(landmarks[k]) - P(landmarks[k - 1])).norm();
      if (walked + step >= 0.5 * total) {
        const double t = (0.5 * total - walked) / step;
        return NearestSkin((1 - t) * P(landmarks[k - 1]) + t * P(landmarks[k]));
      }
      walked += step;
    }
    return landmarks.back();
  }
  // Of `candidates`, the one maximising `score`.
  template <typename Score>
  int Best(const std::vector<int>& candidates, Score score) const {
    int best = -1;
    double best_score = -std::numeric_limits<double>::infinity();
    for (int v : candidates)
      if (score(v) > best_score) best = v, best_score = score(v);
    if (best < 0) throw Error("face preparation: a feature-point rule found no candidate vertex");
    return best;
  }
  std::vector<int> Midline(double y_low, double y_high) const {
    std::vector<int> result;
    for (int v = 0; v < mesh_.vertex_count(); ++v)
      if (skin_[static_cast<std::size_t>(v)] && std::abs(X(v)) < 1e-3 && Y(v) >= y_low && Y(v) <= y_high) result.push_back(v);
    return result;
  }
  std::vector<int> RimSide(double sign, double y_low, double y_high) const {
    std::vector<int> result;
    for (int v : site_.rim)
      if (sign * X(v) > 0 && Y(v) >= y_low && Y(v) <= y_high) result.push_back(v);
    return result;
  }
  int MaxZSkin() const {
    std::vector<int> all;
    for (int v = 0; v < mesh_.vertex_count(); ++v)
      if (skin_[static_cast<std::size_t>(v)]) all.push_back(v);
    return Best(all, [&](int v) { return P(v).z(); });
  }
  const FeaturePointSite& site() const { return site_; }

 private:
  const FeaturePointSite& site_;
  const FaceMesh& mesh_;
  std::vector<bool> skin_;
};

std::vector<int> ToVector(const auto& array) { return std::vector<int>(array.begin(), array.end()); }

// The inner-lip contour from one end to the vertex `middle` (inclusive).
std::vector<int> PathTo(const std::vector<int>& contour, int middle, bool from_front) {
  std::vector<int> path;
  if (from_front) {
    for (int v : contour) {
      path.push_back(v);
      if (v == middle) break;
    }
  } else {
    for (auto it = contour.rbegin(); it != contour.rend(); ++it) {
      path.push_back(*it);
      if (*it == middle) break;
    }
  }
  return path;
}

}  // namespace

std::vector<RigFeaturePoint> ChooseFeaturePoints(const FeaturePointSite& site) {
  const Rules r(site);
  std::vector<RigFeaturePoint> points;
  auto add = [&](const char* id, int vertex, std::string rule) { points.push_back({id, vertex, std::move(rule)}); };
  auto absent = [&](const char* id, std::string why) { points.push_back({id, -1, std::move(why)}); };
  auto landmark = [](int index, const char* what) { return "MediaPipe landmark " + std::to_string(index) + " (" + what + ")"; };

  // Group 9 first where other rules need it: nose tip and the bottom of the nose.
  const int nose_tip = r.MaxZSkin();
  const Eigen::Vector3d tip = r.P(nose_tip), upper_lip = r.P(mp::kUpperLipOuterMiddle);
  const int subnasale = r.Best(r.Midline(upper_lip.y(), tip.y()), [&](int v) {
    // Depth behind the line from the nose tip down to the upper-lip middle (in the y-z plane).
    const Eigen::Vector2d a(tip.y(), tip.z()), b(upper_lip.y(), upper_lip.z()), p(r.Y(v), r.P(v).z());
    const Eigen::Vector2d d = (b - a).normalized();
    return (p - a).y() * d.x() - (p - a).x() * d.y();
  });

  // Group 2: chin, inner lips, jaw.
  const int chin = mp::kChin;
  const int outer_lower = mp::kLowerLipOuterMiddle;
  add("2.1", chin, landmark(chin, "bottom of the chin; the lowest vertex"));
  add("2.2", mp::kUpperLipInnerMiddle, landmark(mp::kUpperLipInnerMiddle, "middle of the inner upper-lip contour"));
  add("2.3", mp::kLowerLipInnerMiddle, landmark(mp::kLowerLipInnerMiddle, "middle of the inner lower-lip contour"));
  add("2.4", mp::kLeftInnerCorner, landmark(mp::kLeftInnerCorner, "left corner of the inner-lip contour"));
  add("2.5", mp::kRightInnerCorner, landmark(mp::kRightInnerCorner, "right corner of the inner-lip contour"));
  const std::string half_inner = "the inner-lip contour vertex at half the contour length from ";
  add("2.6", r.HalfWay(PathTo(site.upper_inner_lip, mp::kUpperLipInnerMiddle, true)), half_inner + "2.2 to 2.4 (upper lip)");
  add("2.7", r.HalfWay(PathTo(site.upper_inner_lip, mp::kUpperLipInnerMiddle, false)), half_inner + "2.2 to 2.5 (upper lip)");
  add("2.8", r.HalfWay(PathTo(site.lower_inner_lip, mp::kLowerLipInnerMiddle, true)), half_inner + "2.3 to 2.4 (lower lip)");
  add("2.9", r.HalfWay(PathTo(site.lower_inner_lip, mp::kLowerLipInnerMiddle, false)), half_inner + "2.3 to 2.5 (lower lip)");
  const double chin_half = 0.5 * (r.Y(outer_lower) + r.Y(chin));
  const int chin_boss = r.Best(r.Midline(r.Y(chin), chin_half), [&](int v) { return r.P(v).z(); });
  add("2.10", chin_boss, "chin boss: the most forward midline vertex in the lower half between 8.2 and 2.1");
  const double lip_corner_x = r.X(mp::kLeftLipCorner);
  add("2.11", r.FrontAt(0.6 * lip_corner_x, r.Y(chin_boss)), "front vertex at x = 0.6 × 8.3.x, y = 2.10.y (left chin corner)");
  add("2.12", r.FrontAt(-0.6 * lip_corner_x, r.Y(chin_boss)), "front vertex at x = 0.6 × 8.4.x, y = 2.10.y (right chin corner)");
  add("2.13", r.Best(r.RimSide(+1, r.Y(chin), r.Y(mp::kLeftLipCorner)), [&](int v) { return r.X(v) - r.Y(v); }),
      "left jaw corner: the rim vertex between 2.1 and 8.3 in height farthest toward left-down (max x − y)");
  add("2.14", r.Best(r.RimSide(-1, r.Y(chin), r.Y(mp::kRightLipCorner)), [&](int v) { return -r.X(v) - r.Y(v); }),
      "right jaw corner: the rim vertex between 2.1 and 8.4 in height farthest toward right-down (max −x − y)");

  // Group 3: eyes.
  add("3.1", mp::kLeftUpperLid, landmark(mp::kLeftUpperLid, "middle of the left upper lid margin"));
  add("3.2", mp::kRightUpperLid, landmark(mp::kRightUpperLid, "middle of the right upper lid margin"));
  add("3.3", mp::kLeftLowerLid, landmark(mp::kLeftLowerLid, "middle of the left lower lid margin"));
  add("3.4", mp::kRightLowerLid, landmark(mp::kRightLowerLid, "middle of the right lower lid margin"));
  add("3.5", site.left_pupil, "pole of the left eyeball (centre of the pupil)");
  add("3.6", site.right_pupil, "pole of the right eyeball (centre of the pupil)");
  add("3.7", 263, landmark(263, "outer corner of the left eye"));
  add("3.8", 133, landmark(133, "inner corner of the right eye (its left corner)"));
  const double left_lid_gap = r.Y(mp::kLeftUpperLid) - r.Y(mp::kLeftLowerLid);
  const double right_lid_gap = r.Y(mp::kRightUpperLid) - r.Y(mp::kRightLowerLid);
  add("3.9", r.FrontAt(r.X(mp::kLeftLowerLid), r.Y(mp::kLeftLowerLid) - 0.5 * left_lid_gap),
      "front vertex half the lid opening below 3.3 (lower outer lid, left)");
  add("3.10", r.FrontAt(r.X(mp::kRightLowerLid), r.Y(mp::kRightLowerLid) - 0.5 * right_lid_gap),
      "front vertex half the lid opening below 3.4 (lower outer lid, right)");
  add("3.11", 362, landmark(362, "inner corner of the left eye (its right corner)"));
  add("3.12", 33, landmark(33, "outer corner of the right eye"));

  // Group 4: eyebrows (needed by the upper outer lid rule).
  auto brow_corner = [&](int top, int bottom) { return r.NearestSkin(0.5 * (r.P(top) + r.P(bottom))); };
  const int left_brow_top = r.Best(ToVector(mp::kLeftBrowTop), [&](int v) { return r.Y(v); });
  const int right_brow_top = r.Best(ToVector(mp::kRightBrowTop), [&](int v) { return r.Y(v); });
  add("3.13", r.FrontAt(r.X(mp::kLeftUpperLid), r.Y(mp::kLeftUpperLid) + 0.3 * (r.Y(left_brow_top) - r.Y(mp::kLeftUpperLid))),
      "front vertex 0.3 of the way from 3.1 up to 4.3 (upper outer lid, left)");
  add("3.14", r.FrontAt(r.X(mp::kRightUpperLid), r.Y(mp::kRightUpperLid) + 0.3 * (r.Y(right_brow_top) - r.Y(mp::kRightUpperLid))),
      "front vertex 0.3 of the way from 3.2 up to 4.4 (upper outer lid, right)");
  add("4.1", brow_corner(336, 285), "skin vertex nearest the midpoint of landmarks 336 and 285 (inner end of the left brow)");
  add("4.2", brow_corner(107, 55), "skin vertex nearest the midpoint of landmarks 107 and 55 (inner end of the right brow)");
  add("4.3", left_brow_top, "the highest of the left brow's upper-edge landmarks 300 293 334 296 336");
  add("4.4", right_brow_top, "the highest of the right brow's upper-edge landmarks 70 63 105 66 107");
  add("4.5", brow_corner(300, 276), "skin vertex nearest the midpoint of landmarks 300 and 276 (outer end of the left brow)");
  add("4.6", brow_corner(70, 46), "skin vertex nearest the midpoint of landmarks 70 and 46 (outer end of the right brow)");

  // Group 5: cheeks.
  const double nose_base_y = r.Y(subnasale);
  const double left_pupil_x = site.left_eye_centre.x(), right_pupil_x = site.right_eye_centre.x();
  add("5.1", r.FrontAt(0.5 * (lip_corner_x + r.X(263)), 0.5 * (nose_base_y + r.Y(mp::kLeftLipCorner))),
      "front vertex midway between 8.3 and 3.7 in x, between 9.15 and 8.3 in y (centre of the left cheek)");
  add("5.2", r.FrontAt(0.5 * (r.X(mp::kRightLipCorner) + r.X(33)), 0.5 * (nose_base_y + r.Y(mp::kRightLipCorner))),
      "front vertex midway between 8.4 and 3.12 in x, between 9.15 and 8.4 in y (centre of the right cheek)");
  add("5.3", r.FrontAt(0.5 * (left_pupil_x + r.X(263)), 0.5 * (r.Y(mp::kLeftLowerLid) + nose_base_y)),
      "front vertex midway between 3.5 and 3.7 in x, between 3.3 and 9.15 in y (left cheek bone)");
  add("5.4", r.FrontAt(0.5 * (right_pupil_x + r.X(33)), 0.5 * (r.Y(mp::kRightLowerLid) + nose_base_y)),
      "front vertex midway between 3.6 and 3.12 in x, between 3.4 and 9.15 in y (right cheek bone)");

  absent("7.1", "not on the mesh: the head pivot (top of the spine) is head.pivot_mm");

  // Group 8: outer lips.
  add("8.1", mp::kUpperLipOuterMiddle, landmark(mp::kUpperLipOuterMiddle, "middle of the outer upper-lip contour"));
  add("8.2", outer_lower, landmark(outer_lower, "middle of the outer lower-lip contour"));
  add("8.3", mp::kLeftLipCorner, landmark(mp::kLeftLipCorner, "left corner of the outer-lip contour"));
  add("8.4", mp::kRightLipCorner, landmark(mp::kRightLipCorner, "right corner of the outer-lip contour"));
  const std::vector<int> upper = ToVector(mp::kOuterUpperLip), lower = ToVector(mp::kOuterLowerLip);
  const std::string half_outer = "skin vertex nearest half-way along the outer-lip landmarks ";
  add("8.5", r.PolylineHalfWay({upper.begin() + 5, upper.end()}), half_outer + "0 267 269 270 409 291 (8.1 to 8.3)");
  add("8.6", r.PolylineHalfWay({upper.begin(), upper.begin() + 6}), half_outer + "61 185 40 39 37 0 (8.4 to 8.1)");
  add("8.7", r.PolylineHalfWay({lower.begin() + 5, lower.end()}), half_outer + "17 314 405 321 375 291 (8.2 to 8.3)");
  add("8.8", r.PolylineHalfWay({lower.begin(), lower.begin() + 6}), half_outer + "61 146 91 181 84 17 (8.4 to 8.2)");
  add("8.9", r.Best({37, 39, 40, 185}, [&](int v) { return r.Y(v); }),
      "the highest of the outer upper-lip landmarks 37 39 40 185 (right peak of the Cupid's bow)");
  add("8.10", r.Best({267, 269, 270, 409}, [&](int v) { return r.Y(v); }),
      "the highest of the outer upper-lip landmarks 267 269 270 409 (left peak of the Cupid's bow)");

  // Group 9: nose and teeth.
  add("9.1", mp::kLeftAla, landmark(mp::kLeftAla, "left nostril border"));
  add("9.2", mp::kRightAla, landmark(mp::kRightAla, "right nostril border"));
  add("9.3", nose_tip, "nose tip: the most forward skin vertex");
  add("9.4", r.FrontAt(0.5 * r.X(mp::kRightAla), nose_base_y), "front vertex at x = 0.5 × 9.2.x, y = 9.15.y (bottom right edge of the nose)");
  add("9.5", r.FrontAt(0.5 * r.X(mp::kLeftAla), nose_base_y), "front vertex at x = 0.5 × 9.1.x, y = 9.15.y (bottom left edge of the nose)");
  add("9.6", r.FrontAt(0.5 * r.X(133), r.Y(133)), "front vertex at x = 0.5 × 3.8.x, y = 3.8.y (right upper edge of the nose bone)");
  add("9.7", r.FrontAt(0.5 * r.X(362), r.Y(362)), "front vertex at x = 0.5 × 3.11.x, y = 3.11.y (left upper edge of the nose bone)");
  add("9.8", site.upper_teeth_top, "middle of the upper teeth's front face, top edge");
  add("9.9", site.lower_teeth_bottom, "middle of the lower teeth's front face, bottom edge");
  add("9.10", site.upper_teeth_bottom, "middle of the upper teeth's front face, bottom edge");
  add("9.11", site.lower_teeth_top, "middle of the lower teeth's front face, top edge");
  const double bridge_y = 0.5 * (r.Y(133) + tip.y());
  add("9.12", r.FrontAt(0.0, bridge_y), "front vertex on the midline half-way from 3.8 down to 9.3 (lower edge of the nose bone)");
  add("9.13", r.FrontAt(0.35 * r.X(mp::kLeftAla), bridge_y), "front vertex at x = 0.35 × 9.1.x, y = 9.12.y (left lower edge of the nose bone)");
  add("9.14", r.FrontAt(0.35 * r.X(mp::kRightAla), bridge_y), "front vertex at x = 0.35 × 9.2.x, y = 9.12.y (right lower edge of the nose bone)");
  add("9.15", subnasale, "bottom of the nose: the midline vertex deepest behind the line from 9.3 to 8.1");

  // Group 10: ears. The mask ends in front of them; only the contact points have vertices.
  const std::string no_ear = "no vertex: the mesh is a face mask without ears";
  for (const char* id : {"10.1", "10.2", "10.3", "10.4", "10.5", "10.6"}) absent(id, no_ear);
  auto rim_at_height = [&](double sign, double y) {
    return r.Best(r.RimSide(sign, -1e9, 1e9), [&](int v) { return -std::abs(r.Y(v) - y); });
  };
  add("10.7", rim_at_height(+1, -20.0), "the left rim vertex nearest 20 mm below the origin (the ear lobe's contact with the face)");
  add("10.8", rim_at_height(-1, -20.0), "the right rim vertex nearest 20 mm below the origin (the ear lobe's contact with the face)");
  add("10.9", rim_at_height(+1, 15.0), "the left rim vertex nearest 15 mm above the origin (the ear's upper contact with the face)");
  add("10.10", rim_at_height(-1, 15.0), "the right rim vertex nearest 15 mm above the origin (the ear's upper contact with the face)");

  // Group 11: hairline; the mask has no skull.
  add("11.1", mp::kForeheadTop, landmark(mp::kForeheadTop, "top of the forehead, taken as the middle of the hairline"));
  const double brow_y = std::max(r.Y(left_brow_top), r.Y(right_brow_top));
  add("11.2", r.Best(r.RimSide(-1, brow_y, 1e9), [&](int v) { return -std::abs(r.X(v) - r.X(33)); }),
      "the upper rim vertex (above the brows) nearest 3.12 in x (right end of the hairline)");
  add("11.3", r.Best(r.RimSide(+1, brow_y, 1e9), [&](int v) { return -std::abs(r.X(v) - r.X(263)); }),
      "the upper rim vertex (above the brows) nearest 3.7 in x (left end of the hairline)");
  for (const char* id : {"11.4", "11.5", "11.6"}) absent(id, "no vertex: the mesh is a face mask without a skull");

  std::sort(points.begin(), points.end(), [](const RigFeaturePoint& a, const RigFeaturePoint& b) {
    auto key = [](const std::string& id) {
      const std::size_t dot = id.find('.');
      return std::pair{std::stoi(id.substr(0, dot)), std::stoi(id.substr(dot + 1))};
    };
    return key(a.id) < key(b.id);
  });
  return points;
}

}  // namespace facecap::face
