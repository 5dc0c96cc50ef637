#include "face/face_prepare.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <tuple>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/mpeg4/fap_table.h"
#include "face/face_landmarks.h"
#include "face/face_parts.h"
#include "face/face_slide.h"
#include "face/face_weights.h"
#include "face/mesh_topology.h"

namespace facecap::face {
namespace {

namespace mp = mediapipe;

constexpr int kSourceVertices = 468;
constexpr int kSourceTriangles = 898;
constexpr int kSubdivisions = 2;
constexpr double kEyeballRadiusMm = 12.0;
constexpr double kIrisRadiusMm = 6.0;
constexpr double kPupilRadiusMm = 2.0;
constexpr double kLidClearanceMm = 0.5;  // between the eyeball and the nearest skin
constexpr double kUpperLipThicknessMm = 13.0;  // outer upper lip (8.1) to the incisors' front face

double Round4(double value) { return std::round(value * 1e4) / 1e4 + 0.0; }  // + 0.0: no "-0.0000"
Eigen::Vector3d Round4(const Eigen::Vector3d& v) { return {Round4(v.x()), Round4(v.y()), Round4(v.z())}; }

// The canonical mesh's inner-lip contours are about 5 mm apart in the middle (the triangles that
// closed the mouth spanned the gap); once cut, the neutral mouth would stand open. Each pair of
// facing contour vertices moves toward their midpoint, leaving kNeutralLipGapMm, so the neutral face
// has closed lips with a slit between them (pressed lips, which skinning cannot flatten, then meet
// no sooner than a real mouth's).
constexpr double kNeutralLipGapMm = 1.0;
void CloseLips(FaceMesh& mesh) {
  for (std::size_t k = 1; k + 1 < mp::kInnerUpperLip.size(); ++k) {
    Eigen::Vector3d& upper = mesh.vertices[static_cast<std::size_t>(mp::kInnerUpperLip[k])];
    Eigen::Vector3d& lower = mesh.vertices[static_cast<std::size_t>(mp::kInnerLowerLip[k])];
    const double gap = upper.y() - lower.y();
    if (gap <= kNeutralLipGapMm) continue;
    const double move = 0.5 * (gap - kNeutralLipGapMm);
    upper.y() -= move;
    lower.y() += move;
  }
}

// Removes the triangles whose three corners all lie on `contour` (the ones closing a hole there)
// and checks that they were a disc: contour size − 2 triangles.
void CutAlong(Triangles& triangles, const std::vector<int>& contour, const std::string& what) {
  const std::set<int> on(contour.begin(), contour.end());
  const std::size_t before = triangles.size();
  std::erase_if(triangles, [&](const std::array<int, 3>& t) { return on.count(t[0]) && on.count(t[1]) && on.count(t[2]); });
  const std::size_t removed = before - triangles.size();
  if (removed != on.size() - 2)
    throw Error("face preparation: cutting " + what + " removed " + std::to_string(removed) + " triangles, expected " +
                std::to_string(on.size() - 2) + " (a triangulated disc inside the contour)");
}

const std::vector<int>& LoopWith(const std::vector<std::vector<int>>& loops, int vertex, const std::string& what) {
  for (const auto& loop : loops)
    if (std::find(loop.begin(), loop.end(), vertex) != loop.end()) return loop;
  throw Error("face preparation: no boundary loop passes through " + what + " (vertex " + std::to_string(vertex) + ")");
}

// The two halves of the mouth loop between the corners, each from the left corner to the right.
void SplitMouthLoop(const std::vector<int>& loop, std::vector<int>& upper, std::vector<int>& lower) {
  const auto n = loop.size();
  const auto left = static_cast<std::size_t>(std::find(loop.begin(), loop.end(), mp::kLeftInnerCorner) - loop.begin());
  std::vector<int> forward, backward;
  for (std::size_t k = 0; k < n; ++k) {
    forward.push_back(loop[(left + k) % n]);
    if (forward.back() == mp::kRightInnerCorner) break;
  }
  for (std::size_t k = 0; k < n; ++k) {
    backward.push_back(loop[(left + n - k) % n]);
    if (backward.back() == mp::kRightInnerCorner) break;
  }
  const bool forward_is_upper = std::find(forward.begin(), forward.end(), mp::kUpperLipInnerMiddle) != forward.end();
  upper = forward_is_upper ? forward : backward;
  lower = forward_is_upper ? backward : forward;
}

// Eyeball centre behind an eye hole: x, y the hole's centroid; z the most forward depth at which
// every skin vertex stays kLidClearanceMm outside the ball.
Eigen::Vector3d EyeballCentre(const FaceMesh& mesh, const std::vector<int>& hole, const std::vector<bool>& skin) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double front = -1e9;
  for (int v : hole) centroid += mesh.vertices[static_cast<std::size_t>(v)], front = std::max(front, mesh.vertices[static_cast<std::size_t>(v)].z());
  centroid /= static_cast<double>(hole.size());
  for (double z = front; z > front - 4 * kEyeballRadiusMm; z -= 0.05) {
    const Eigen::Vector3d centre(centroid.x(), centroid.y(), z);
    bool clear = true;
    for (int v = 0; v < mesh.vertex_count() && clear; ++v)
      clear = !skin[static_cast<std::size_t>(v)] || (mesh.vertices[static_cast<std::size_t>(v)] - centre).norm() >= kEyeballRadiusMm + kLidClearanceMm;
    if (clear) return Round4(centre);
  }
  throw Error("face preparation: no depth behind the eye hole leaves the eyeball clear of the skin");
}

// Influence radius (mm) of each skinned FAP on this face.
double SkinRadiusMm(int id) {
  // Lips and corners: wide enough that the simulated actor's poses and the synthesis ranges turn no
  // triangle over with every other lip point held (12 / 15 mm did; tests/face/face_validity_test).
  if (id == 6 || id == 7 || id == 12 || id == 13 || (id >= 53 && id <= 54) || id == 59 || id == 60) return 25.0;  // lip corners
  if (id == 18) return 18.0;                                                                                  // chin boss
  if (id >= 19 && id <= 22) return 7.0;                                                                       // eyelids
  if (id >= 31 && id <= 38) return 15.0;  // eyebrows (squeeze's own: SqueezeRadiusMm)
  if (id == 39 || id == 40) return 25.0;                                                                      // cheek puff
  if (id == 41 || id == 42) return 20.0;                                                                      // cheek bones
  if (id == 61 || id == 62) return 8.0;                                                                       // nostrils
  if (id == 63 || id == 64) return 12.0;                                                                      // nose tip
  return 18.0;                                                                                                // the lips
}

// Whether a skinned FAP moves skin over bone, so its depth follows the surface (face_slide.h):
// the brows over the forehead, the cheeks over the cheek bones, the chin boss over the mandible.
// Not: the lips' own up-and-down motion and their protrusion (soft bodies that roll and push out),
// cheek puffing (along the normal), eyelids (they close over the eyeball by their own maps), the
// nose, and the corners' raise (a corner rises into the cheek's bulge, up and back, and goes down
// with the jaw, down and back: neither along the tangent plane at the corner). The corners'
// stretch slides over the dental arch with one slope for its whole map (CornerDepthPerMm): with
// per-vertex slopes the inner lip and the outer corner slide apart and the corner folds
// (docs/face-model.md, "Surface slide").
bool SlidesOverBone(int id) { return id == 18 || (id >= 31 && id <= 38) || id == 41 || id == 42; }

// The lip corners' depth, which no FAP reads, from the face's anatomy (docs/face-model.md,
// "Lip corners' depth"): stretched sideways a corner slides around the dental arch, so the whole
// corner (inner and outer lip as one) takes the skin's slope at the outer corner; raised it is
// pulled toward the cheekbone (zygomaticus major), so it takes the depth per height of the line
// from the corner to the cheekbone's feature point (5.3 / 5.4). 0 for every other FAP.
double CornerDepthPerMm(int id, const FaceMesh& mesh, const FaceRig& rig) {
  const bool left = id == 6 || id == 53 || id == 12 || id == 59;
  const bool right = id == 7 || id == 54 || id == 13 || id == 60;
  if (!left && !right) return 0.0;
  const Eigen::Vector3d corner = mesh.vertices[static_cast<std::size_t>(rig.FeaturePointVertex(left ? "8.3" : "8.4"))];
  if (id == 6 || id == 7 || id == 53 || id == 54) {
    const Eigen::Matrix2Xf slopes = SurfaceSlopes(mesh, SurfaceGraph(mesh), rig.skinning.slide_max_slope);
    return Round4(slopes(0, rig.FeaturePointVertex(left ? "8.3" : "8.4")));
  }
  const Eigen::Vector3d cheekbone = mesh.vertices[static_cast<std::size_t>(rig.FeaturePointVertex(left ? "5.3" : "5.4"))];
  return Round4((cheekbone.z() - corner.z()) / (cheekbone.y() - corner.y()));
}

// The depth a lip corner takes per mm of the jaw's drop: a corner rides on the mandible's rotation
// about the condyle axis, which takes a point at the corner's height back by θ·(y − y_pivot) for
// θ = drop / rotation_radius (the corner's height, measured by FAP 12 / 59, already goes down
// with the jaw; its depth is what no FAP carries). The condyle's glide, which brings the chin's
// path back to straight down, moves the mandible under the lips and does not pull the corner.
double CornerDepthPerJawMm(int id, const FaceMesh& mesh, const FaceRig& rig) {
  if (id != 12 && id != 13 && id != 59 && id != 60) return 0.0;
  const char* point = id == 12 ? "2.4" : id == 13 ? "2.5" : id == 59 ? "8.3" : "8.4";
  const double y = mesh.vertices[static_cast<std::size_t>(rig.FeaturePointVertex(point))].y();
  return Round4((y - rig.jaw.pivot_mm.y()) / rig.jaw.rotation_radius_mm);
}

// squeeze_*_eyebrow's radius: the corrugator supercilii runs from the inner end of the brow ridge
// to the skin above the middle of the brow, where its pull has faded to half (the brow's middle,
// 4.3 / 4.4, follows the inner end by half): r = d(4.1, 4.3) / √ln 2, d the edge distance.
double SqueezeRadiusMm(int id, const FaceMesh& mesh, const FaceRig& rig) {
  const EdgeGraph graph = SurfaceGraph(mesh);
  const int inner = rig.FeaturePointVertex(id == 37 ? "4.1" : "4.2");
  const int middle = rig.FeaturePointVertex(id == 37 ? "4.3" : "4.4");
  const double d = EdgeDistances(graph, inner, 200.0)[static_cast<std::size_t>(middle)];
  if (!std::isfinite(d)) throw Error("face preparation: the inner and middle brow points are not connected over the skin");
  return Round4(d / std::sqrt(std::log(2.0)));
}

// Driven points (RigDrivenPoint): coordinates no FAP reads whose motion the actor's truth ties to
// FAPs at other points, with the shares measured on the simulated actor (sim's shape basis: per mm
// of an articulator, 5.1 y rises 0.6 with the cheek lift; 5.3 y — FAP 41 — 1.0 with the lift, 0.5
// with the corner raise, −0.1 with the jaw's drop; 8.3 y — FAP 59 — 1.0 with the corner raise,
// −0.4 with the drop; 8.5 / 8.7 x 0.5 of the corner's stretch and rounding, where 8.3 x — FAP 53
// — also moves 0.3 with the corner raise). Solving for the articulators in the FAPs gives the
// rules below; shares are per FAPU, so the actor's FAPU ratios enter, taken from the reference
// layout (data/layouts/paper29.json: ENS0 37.8, MNS0 24.0, MW0 50.0 mm). docs/face-model.md,
// "Driven points", has the derivation and what they reach.
std::vector<RigDrivenPoint> DrivenPoints() {
  constexpr double kEnsOverMns = 37.8 / 24.0, kMnsOverMw = 24.0 / 50.0;
  std::vector<RigDrivenPoint> points;
  // The cheek (5.1 / 5.2) rises with the cheek lift alone, 0.6 of the cheekbone's: FAP 41 less
  // the half of the corner raise (and the tenth of the drop) the cheekbone reading carries.
  for (const auto& [point, lift, corner] : {std::tuple{"5.1", 41, 59}, std::tuple{"5.2", 42, 60}})
    points.push_back({point, 1, core::FapUnit::kMNS, 15.0,
                      {{lift, Round4(0.6 * kEnsOverMns)}, {corner, -0.3}, {3, -0.06}},
                      "cheek lift only: 0.6 x (cheekbone lift - 0.5 corner raise - 0.1 jaw drop), the actor's ratios in FAPU"});
  // The lip sides sideways move half as far as the corner's stretch, without the corner raise's
  // outward pull (0.3 of its rise); the lower ones also follow the jaw's shift, by 0.7 (the
  // realistic actor's share: the simple actor does not shift its jaw). One map per side for the
  // inner and outer corner maps' sum there (before, each reached the sides at 0.36-0.48 and the
  // two added up). Radius 14 mm: at 11 mm the corrections folded 2 triangles in a wide open spread.
  for (const auto& [point, stretch, corner, side, lower] :
       {std::tuple{"8.5", 53, 59, 1.0, false}, std::tuple{"8.6", 54, 60, -1.0, false}, std::tuple{"8.7", 53, 59, 1.0, true},
        std::tuple{"8.8", 54, 60, -1.0, true}}) {
    RigDrivenPoint driven{point, 0, core::FapUnit::kMW, 14.0,
                          {{stretch, 0.5 * side}, {corner, Round4(-0.15 * kMnsOverMw * side)}, {3, Round4(-0.06 * kMnsOverMw * side)}},
                          "half the corner's stretch, without the corner raise's outward pull: 0.5 x (corner x - 0.3 corner raise)"};
    if (lower) {
      driven.terms.push_back({15, -0.7});
      driven.rule += "; the lower lip follows the jaw's shift by 0.7";
    }
    points.push_back(std::move(driven));
  }
  // The chin boss's depth (2.10 z) follows the chin's (FAP 14, thrust_jaw, read at 2.1) and comes
  // forward by 0.05 of the jaw's opening (both actors' ratio), instead of the mandible's thrust and
  // its turn, which counted the turn's swing twice (slope 1.47 against the truth).
  points.push_back({"2.10", 2, core::FapUnit::kMNS, 15.0, {{14, 1.0}, {3, 0.05}},
                    "the chin's depth and 0.05 of the jaw's opening: the chin boss moves with the chin"});
  return points;
}

FaceRig BuildRig(const FaceMesh& mesh, const FeaturePointSite& site, const std::vector<RigFeaturePoint>& points,
                 const VertexRange& cavity, const VertexRange& lower_teeth, const VertexRange& left_eye,
                 const VertexRange& right_eye, const std::string& source_name) {
  FaceRig rig;
  rig.name = "mediapipe";
  rig.description = "MediaPipe's canonical face mesh prepared by facecap (face/face_prepare.h) from " +
                    std::filesystem::path(source_name).filename().string() +
                    ": cut mouth and eyes, Loop-subdivided twice, with inner lips, mouth bowl, teeth and eyeballs";
  rig.feature_points = points;
  auto at = [&](const char* id) { return mesh.vertices[static_cast<std::size_t>(rig.FeaturePointVertex(id))]; };
  rig.fapu.irisd0 = Round4(at("3.1").y() - at("3.3").y());
  rig.fapu.es0 = Round4(at("3.5").x() - at("3.6").x());
  rig.fapu.ens0 = Round4(at("3.5").y() - at("9.15").y());
  rig.fapu.mns0 = Round4(at("9.15").y() - at("2.2").y());
  rig.fapu.mw0 = Round4(at("8.3").x() - at("8.4").x());
  rig.fapu.Check();

  for (int id = 3; id <= 68; ++id) {
    if (id == 29 || id == 30 || (id >= 43 && id <= 47) || id >= 65) continue;
    RigFap fap;
    fap.id = id;
    if (id == 3 || id == 14 || id == 15) fap.kind = FapKind::kJaw;
    else if (id >= 23 && id <= 28) fap.kind = FapKind::kEyeball;
    else if (id >= 48 && id <= 50) fap.kind = FapKind::kHead;
    else {
      fap.radius_mm = id == 37 || id == 38 ? SqueezeRadiusMm(id, mesh, rig) : SkinRadiusMm(id);
      fap.slides = SlidesOverBone(id);
      if (id == 16) fap.plateau_to = "8.2";  // the lower lip protrudes as a body: inner and outer midpoints alike
      if (id == 17) fap.plateau_to = "8.1";  // the upper lip likewise (the marker map reads 8.1 for 2.2)
      // The lips protrude; their corners stay on the dental arch (rounding moves them inward
      // along it, which the stretch's depth below gives).
      if (id == 16 || id == 17) fap.held_at = {"8.3", "8.4"};
      fap.depth_per_mm = CornerDepthPerMm(id, mesh, rig);
    }
    rig.faps.push_back(fap);
  }
  rig.unsupported = {{1, "viseme: compound, no unit; expand visemes into low-level FAPs before playing"},
                     {2, "expression: compound, no unit; expand expressions into low-level FAPs before playing"},
                     {29, "dilate_l_pupil: the pupil is a coloured cap of the eyeball, not a deformable ring"},
                     {30, "dilate_r_pupil: the pupil is a coloured cap of the eyeball, not a deformable ring"}};
  for (int id = 43; id <= 47; ++id) rig.unsupported.push_back({id, std::string(core::FindFap(id)->name) + ": the face has no tongue"});
  for (int id = 65; id <= 68; ++id) rig.unsupported.push_back({id, std::string(core::FindFap(id)->name) + ": the mask has no ears"});

  rig.left_eye = {left_eye, site.left_eye_centre};
  rig.right_eye = {right_eye, site.right_eye_centre};
  RigJaw& jaw = rig.jaw;
  // The condyle lies just in front of the tragus and a little below it; the origin is between the
  // face-oval points in front of the ears.
  jaw.pivot_mm = {0.0, -5.0, 5.0};
  jaw.axis = Eigen::Vector3d::UnitX();
  jaw.upper_lip_contour = site.upper_inner_lip;
  jaw.lower_lip_contour = site.lower_inner_lip;
  jaw.upper_lip_outer_contour = site.upper_outer_lip;
  jaw.lower_lip_outer_contour = site.lower_outer_lip;
  // The lower lip reaches the full jaw drop at its half-way feature points (2.8, 2.9, 8.7, 8.8),
  // which follow the chin; the ramp from the corners is as long as that allows (gentlest slope).
  const double half_width = 0.5 * (at("2.4").x() - at("2.5").x());
  double ramp = half_width;
  for (const auto& [point, corner] : {std::pair{"2.8", "2.4"}, std::pair{"2.9", "2.5"}, std::pair{"8.7", "8.3"}, std::pair{"8.8", "8.4"}})
    ramp = std::min(ramp, std::abs(at(corner).x() - at(point).x()));
  jaw.corner_ramp = std::floor(100.0 * ramp / half_width) / 100.0;
  jaw.fixed_above_y_mm = at("9.15").y();
  jaw.rigid_below_y_mm = at("2.10").y();
  jaw.followers = {"2.3", "2.8", "2.9", "2.10", "8.2", "8.7", "8.8"};
  jaw.lower_teeth = lower_teeth;
  jaw.cavity = cavity;
  jaw.cavity_hinge_y_mm = Round4(0.5 * (at("2.4").y() + at("2.5").y()));
  for (RigFap& fap : rig.faps)
    if (fap.kind == FapKind::kSkin) fap.depth_per_jaw_mm = CornerDepthPerJawMm(fap.id, mesh, rig);
  rig.head_pivot_mm = {0.0, -30.0, -20.0};
  rig.driven_points = DrivenPoints();
  return rig;
}

}  // namespace

PreparedFace PrepareFace(const FaceMesh& source, const std::string& source_name) {
  if (source.vertex_count() != kSourceVertices || source.triangle_count() != kSourceTriangles)
    throw Error("face preparation: " + source_name + " has " + std::to_string(source.vertex_count()) + " vertices and " +
                std::to_string(source.triangle_count()) + " triangles; MediaPipe's canonical face mesh has 468 and 898");
  mp::CheckLandmarks(source);

  PreparedFace face;
  FaceMesh& mesh = face.mesh;
  // cm → mm; the origin between the face-oval points in front of the ears.
  const Eigen::Vector3d origin_cm =
      0.5 * (source.vertices[static_cast<std::size_t>(mp::kLeftOval)] + source.vertices[static_cast<std::size_t>(mp::kRightOval)]);
  for (const auto& v : source.vertices) mesh.vertices.push_back(10.0 * (v - origin_cm));

  CloseLips(mesh);

  Triangles skin = source.triangles;
  std::vector<int> mouth(mp::kInnerUpperLip.begin(), mp::kInnerUpperLip.end());
  mouth.insert(mouth.end(), mp::kInnerLowerLip.begin() + 1, mp::kInnerLowerLip.end() - 1);
  CutAlong(skin, mouth, "the mouth along the inner-lip contour");
  CutAlong(skin, {mp::kLeftEyeMargin.begin(), mp::kLeftEyeMargin.end()}, "the left eye along its lid margin");
  CutAlong(skin, {mp::kRightEyeMargin.begin(), mp::kRightEyeMargin.end()}, "the right eye along its lid margin");
  for (int level = 0; level < kSubdivisions; ++level) LoopSubdivide(mesh.vertices, skin);
  for (auto& v : mesh.vertices) v = Round4(v);
  for (const auto& t : skin) mesh.AddTriangle(t[0], t[1], t[2], FacePart::kSkin);

  const std::vector<std::vector<int>> loops = BoundaryLoops(skin);
  if (loops.size() != 4)
    throw Error("face preparation: the cut skin has " + std::to_string(loops.size()) + " boundary loops, expected 4 (rim, mouth, two eyes)");
  FeaturePointSite site;
  site.mesh = &mesh;
  const std::vector<int>& mouth_loop = LoopWith(loops, mp::kUpperLipInnerMiddle, "the mouth");
  SplitMouthLoop(mouth_loop, site.upper_inner_lip, site.lower_inner_lip);
  site.rim = LoopWith(loops, mp::kForeheadTop, "the rim");
  {
    // The outer-lip contours along the subdivided edges between their landmarks, left to right.
    const EdgeGraph graph = BuildEdgeGraph(mesh.vertices, skin);
    for (const auto& [landmarks, path] : {std::pair{&mp::kOuterUpperLip, &site.upper_outer_lip},
                                          std::pair{&mp::kOuterLowerLip, &site.lower_outer_lip}}) {
      for (std::size_t k = landmarks->size() - 1; k > 0; --k) {
        const std::vector<int> piece = ShortestPath(graph, (*landmarks)[k], (*landmarks)[k - 1]);
        if (piece.empty()) throw Error("face preparation: the outer-lip contour is not connected");
        path->insert(path->end(), piece.begin() + (path->empty() ? 0 : 1), piece.end());
      }
    }
  }
  std::vector<bool> is_skin(mesh.vertices.size(), true);

  // Inner lips into the bowl; the bowl's rim lies just behind the deepest point of the contour.
  double deepest = 1e9, top = -1e9, bottom = 1e9;
  Eigen::Vector3d mouth_centre = Eigen::Vector3d::Zero();
  for (int v : mouth_loop) {
    const Eigen::Vector3d& p = mesh.vertices[static_cast<std::size_t>(v)];
    deepest = std::min(deepest, p.z()), top = std::max(top, p.y()), bottom = std::min(bottom, p.y());
    mouth_centre += p;
  }
  mouth_centre /= static_cast<double>(mouth_loop.size());
  const double half_width = 0.5 * (mesh.vertices[static_cast<std::size_t>(mp::kLeftInnerCorner)].x() -
                                   mesh.vertices[static_cast<std::size_t>(mp::kRightInnerCorner)].x());
  const double rim_z = Round4(deepest - 2.0);
  // Teeth: the upper incisors' front face lies a lip's thickness behind the outer upper lip's
  // middle (8.1, landmark 0; soft-tissue upper lip thickness at the vermilion, 13 mm in adults),
  // their edge 2 mm below the mouth line (what shows of them when the lips part); the lower
  // incisors stand just behind the upper ones (their slab's thickness + 0.5 mm), their edge at the
  // mouth line, 2 mm above the upper ones' (overbite). They stood behind the mouth bowl's rim,
  // 16 mm behind the lips' contact line, and did not show.
  const double mouth_line = 0.5 * (top + bottom);
  ToothArch upper_arch;
  const double upper_lip_z = mesh.vertices[static_cast<std::size_t>(mp::kUpperLipOuterMiddle)].z();
  upper_arch.front_mm = Round4(Eigen::Vector3d(0.0, mouth_line + 7.0, upper_lip_z - kUpperLipThicknessMm));
  upper_arch.height_mm = 9.0;
  ToothArch lower_arch = upper_arch;
  lower_arch.upper = false;
  lower_arch.radius_mm = 20.0;
  lower_arch.front_mm =
      Round4(Eigen::Vector3d(0.0, mouth_line - 8.0, upper_arch.front_mm.z() - upper_arch.thickness_mm - 0.5));
  lower_arch.height_mm = 8.0;
  // The inner lips end on the teeth (1 mm in front of the upper arch), or just inside the bowl's
  // rim where the arch curves back behind it, so the bowl closes the mouth at the sides.
  AddLipInnerSurface(
      mesh, mouth_loop, [&](double x) { return Round4(std::max(rim_z - 1.0, ToothArchFrontZ(upper_arch, x) + 1.0)); }, 0.2, 3);
  const VertexRange cavity =
      AddMouthBowl(mesh, Round4(Eigen::Vector3d(0.0, mouth_centre.y(), rim_z)), {half_width + 2.0, 16.0, 28.0});

  AddToothArch(mesh, upper_arch, site.upper_teeth_top, site.upper_teeth_bottom);
  const VertexRange lower_teeth = AddToothArch(mesh, lower_arch, site.lower_teeth_top, site.lower_teeth_bottom);
  is_skin.resize(mesh.vertices.size(), false);

  site.left_eye_centre = EyeballCentre(mesh, LoopWith(loops, mp::kLeftUpperLid, "the left eye"), is_skin);
  site.right_eye_centre = EyeballCentre(mesh, LoopWith(loops, mp::kRightUpperLid, "the right eye"), is_skin);
  const VertexRange left_eye = AddEyeball(mesh, site.left_eye_centre, kEyeballRadiusMm, kIrisRadiusMm, kPupilRadiusMm, site.left_pupil);
  const VertexRange right_eye = AddEyeball(mesh, site.right_eye_centre, kEyeballRadiusMm, kIrisRadiusMm, kPupilRadiusMm, site.right_pupil);
  for (auto& v : mesh.vertices) v = Round4(v);

  face.rig = BuildRig(mesh, site, ChooseFeaturePoints(site), cavity, lower_teeth, left_eye, right_eye, source_name);
  return face;
}

std::string PreparedFaceNotice() {
  return "face.obj is derived from canonical_face_model.obj of Google's MediaPipe Face Mesh\n"
         "(mediapipe/modules/face_geometry/data/canonical_face_model.obj, Apache License 2.0, see LICENSE).\n"
         "facecap modified it: converted to millimetres in facecap's head frame, cut the mouth and the eyes,\n"
         "subdivided it, and added inner lips, a mouth cavity, teeth and eyeballs (face/face_prepare.h).\n";
}

void WritePreparedFace(const PreparedFace& face, const std::filesystem::path& folder, const std::filesystem::path& license) {
  const std::string license_text = io::ReadFileBytes(license);
  std::error_code error;
  std::filesystem::create_directories(folder, error);
  if (error) throw IoError("cannot create " + folder.string() + ": " + error.message());
  const std::string header = "facecap face \"" + face.rig.name + "\": " + std::to_string(face.mesh.vertex_count()) +
                             " vertices, " + std::to_string(face.mesh.triangle_count()) +
                             " triangles; millimetres, MPEG-4 head frame (+x the face's left, +y up, +z forward)\n" +
                             PreparedFaceNotice();
  io::WriteFileAtomically(folder / "face.obj", ObjText(face.mesh, header));
  io::WriteFileAtomically(folder / "rig.json", RigToJson(face.rig));
  io::WriteFileAtomically(folder / "NOTICE", PreparedFaceNotice());
  io::WriteFileAtomically(folder / "LICENSE", license_text);
}

}  // namespace facecap::face
