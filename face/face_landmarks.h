#pragma once
// MediaPipe canonical-mesh landmarks the preparation relies on, their checks against the geometry,
// and the rules that put the MPEG-4 feature points on the prepared mesh. Internal to face_prepare.
#include <array>
#include <vector>

#include "face/face_mesh.h"
#include "face/face_rig.h"

namespace facecap::face::mediapipe {

// Inner-lip contour, corner to corner through the middle (README of the source mesh).
inline constexpr std::array<int, 11> kInnerUpperLip{78, 191, 80, 81, 82, 13, 312, 311, 310, 415, 308};
inline constexpr std::array<int, 11> kInnerLowerLip{78, 95, 88, 178, 87, 14, 317, 402, 318, 324, 308};
// Outer-lip contour, right corner (61) to left corner (291).
inline constexpr std::array<int, 11> kOuterUpperLip{61, 185, 40, 39, 37, 0, 267, 269, 270, 409, 291};
inline constexpr std::array<int, 11> kOuterLowerLip{61, 146, 91, 181, 84, 17, 314, 405, 321, 375, 291};
// Lid margins: the face's right eye (33 outer, 133 inner) and left eye (263 outer, 362 inner).
inline constexpr std::array<int, 16> kRightEyeMargin{33, 7, 163, 144, 145, 153, 154, 155, 133, 173, 157, 158, 159, 160, 161, 246};
inline constexpr std::array<int, 16> kLeftEyeMargin{263, 249, 390, 373, 374, 380, 381, 382, 362, 398, 384, 385, 386, 387, 388, 466};
// Eyebrows, upper and lower edges, outer end first.
inline constexpr std::array<int, 5> kRightBrowTop{70, 63, 105, 66, 107};
inline constexpr std::array<int, 5> kRightBrowBottom{46, 53, 52, 65, 55};
inline constexpr std::array<int, 5> kLeftBrowTop{300, 293, 334, 296, 336};
inline constexpr std::array<int, 5> kLeftBrowBottom{276, 283, 282, 295, 285};
inline constexpr int kUpperLipInnerMiddle = 13, kLowerLipInnerMiddle = 14;
inline constexpr int kUpperLipOuterMiddle = 0, kLowerLipOuterMiddle = 17;
inline constexpr int kLeftLipCorner = 291, kRightLipCorner = 61, kLeftInnerCorner = 308, kRightInnerCorner = 78;
inline constexpr int kChin = 152, kForeheadTop = 10, kLeftAla = 327, kRightAla = 98;
inline constexpr int kLeftUpperLid = 386, kLeftLowerLid = 374, kRightUpperLid = 159, kRightLowerLid = 145;
inline constexpr int kLeftOval = 454, kRightOval = 234;  // face oval beside the ears

// Throws Error naming the landmark and what the geometry shows when an index does not sit where
// the preparation expects it (source in MediaPipe's cm, before any change).
void CheckLandmarks(const FaceMesh& source);

}  // namespace facecap::face::mediapipe

namespace facecap::face {

// What the feature-point rules look at: the finished mesh (rounded), its surface, and where the
// preparation put things.
struct FeaturePointSite {
  const FaceMesh* mesh = nullptr;
  std::vector<int> upper_inner_lip;  // subdivided contour, left corner (2.4) → right corner (2.5)
  std::vector<int> lower_inner_lip;
  std::vector<int> upper_outer_lip;  // subdivided outer contour, left corner (8.3) → right corner (8.4)
  std::vector<int> lower_outer_lip;
  std::vector<int> rim;              // the outer boundary loop
  int left_pupil = -1, right_pupil = -1;
  Eigen::Vector3d left_eye_centre, right_eye_centre;
  int upper_teeth_top = -1, upper_teeth_bottom = -1, lower_teeth_top = -1, lower_teeth_bottom = -1;
};

// Every MPEG-4 feature point of groups 2, 3, 4, 5, 8, 9, 10, 11 (and 7.1, which no vertex
// carries), with the vertex and the rule that chose it. Throws Error when a rule finds nothing.
std::vector<RigFeaturePoint> ChooseFeaturePoints(const FeaturePointSite& site);

}  // namespace facecap::face
