#pragma once
// The MPEG-4 facial animation parameter (FAP) table: which FAPs exist, the unit (FAPU) each is
// measured in, the head-frame direction a positive value moves its feature point, and the subset
// of 38 FAPs that surface-marker data supports (Beskow & Nordenberg use exactly these).
//
// Head frame (MPEG-4): +x toward the face's LEFT, +y up, +z forward (out of the nose).
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace facecap::core {

// FAP units. Distances are measured on the neutral face (see fapu.h) and divided by 1024;
// kAU (angle unit) is 1e-5 rad.
enum class FapUnit { kMNS, kMW, kENS, kES, kIRISD, kAU };

const char* ToString(FapUnit unit);  // "MNS", "MW", "ENS", "ES", "IRISD", "AU"

struct FapDefinition {
  int id = 0;                // 1..68, as numbered in ISO/IEC 14496-2
  std::string_view name;     // e.g. "open_jaw"
  FapUnit unit = FapUnit::kMNS;
  // Unit vector in the head frame along which a positive value moves the feature point.
  // Zero for rotations (eyeballs, head, tongue roll) and pupil dilation, which have no direction.
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();
  std::string_view feature_point;  // e.g. "2.1"; empty for the compound FAPs 1 and 2
  // Unidirectional FAPs only take values >= 0 in the standard (open_jaw cannot go negative).
  bool unidirectional = false;
};

// The 38 FAPs that 29 surface markers support, in ascending id order: 3–18, 31–42, 51–60.
// Units, directions and feature points follow the standard (FACTS.md §3); exact, not estimated.
const std::vector<FapDefinition>& MarkerFaps();
// Their ids in the same order (3, 4, …, 18, 31, …, 42, 51, …, 60).
std::vector<int> MarkerFapIds();
// Position of `id` within MarkerFaps(), or -1 when `id` is not one of the 38.
int MarkerFapIndex(int id);

// The definition of any FAP 3..68 (the 38 above plus eyelids, eyeballs, tongue, head, nose and
// ears, which are informative here: no marker drives them). nullptr for 1 and 2 (viseme and
// expression are compound and carry no unit; see FapSequence) and for ids outside 1..68.
const FapDefinition* FindFap(int id);

}  // namespace facecap::core
