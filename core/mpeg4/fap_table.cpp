#include "core/mpeg4/fap_table.h"

#include <array>

namespace facecap::core {
namespace {

// Directions named as in the standard's tables: "left" is the face's left (+x).
enum class Dir { kNone, kDown, kUp, kLeft, kRight, kForward };

Eigen::Vector3d ToVector(Dir dir) {
  switch (dir) {
    case Dir::kNone: return Eigen::Vector3d::Zero();
    case Dir::kDown: return Eigen::Vector3d(0, -1, 0);
    case Dir::kUp: return Eigen::Vector3d(0, 1, 0);
    case Dir::kLeft: return Eigen::Vector3d(1, 0, 0);
    case Dir::kRight: return Eigen::Vector3d(-1, 0, 0);
    case Dir::kForward: return Eigen::Vector3d(0, 0, 1);
  }
  return Eigen::Vector3d::Zero();
}

struct Row {
  int id;
  std::string_view name;
  FapUnit unit;
  Dir dir;
  std::string_view feature_point;
  bool unidirectional;
};

using U = FapUnit;
constexpr bool kUni = true;
constexpr bool kBi = false;

// ISO/IEC 14496-2 Annex C, FAPs 3..68. Rows 3–18, 31–42 and 51–60 are the marker subset checked
// against FACTS.md §3; the others are informative (no marker drives them).
constexpr std::array<Row, 66> kRows{{
    {3, "open_jaw", U::kMNS, Dir::kDown, "2.1", kUni},
    {4, "lower_t_midlip", U::kMNS, Dir::kDown, "2.2", kBi},
    {5, "raise_b_midlip", U::kMNS, Dir::kUp, "2.3", kBi},
    {6, "stretch_l_cornerlip", U::kMW, Dir::kLeft, "2.4", kBi},
    {7, "stretch_r_cornerlip", U::kMW, Dir::kRight, "2.5", kBi},
    {8, "lower_t_lip_lm", U::kMNS, Dir::kDown, "2.6", kBi},
    {9, "lower_t_lip_rm", U::kMNS, Dir::kDown, "2.7", kBi},
    {10, "raise_b_lip_lm", U::kMNS, Dir::kUp, "2.8", kBi},
    {11, "raise_b_lip_rm", U::kMNS, Dir::kUp, "2.9", kBi},
    {12, "raise_l_cornerlip", U::kMNS, Dir::kUp, "2.4", kBi},
    {13, "raise_r_cornerlip", U::kMNS, Dir::kUp, "2.5", kBi},
    {14, "thrust_jaw", U::kMNS, Dir::kForward, "2.1", kUni},
    {15, "shift_jaw", U::kMW, Dir::kRight, "2.1", kBi},
    {16, "push_b_lip", U::kMNS, Dir::kForward, "2.3", kBi},
    {17, "push_t_lip", U::kMNS, Dir::kForward, "2.2", kBi},
    {18, "depress_chin", U::kMNS, Dir::kUp, "2.10", kBi},
    {19, "close_t_l_eyelid", U::kIRISD, Dir::kDown, "3.1", kBi},
    {20, "close_t_r_eyelid", U::kIRISD, Dir::kDown, "3.2", kBi},
    {21, "close_b_l_eyelid", U::kIRISD, Dir::kUp, "3.3", kBi},
    {22, "close_b_r_eyelid", U::kIRISD, Dir::kUp, "3.4", kBi},
    {23, "yaw_l_eyeball", U::kAU, Dir::kNone, "3.5", kBi},
    {24, "yaw_r_eyeball", U::kAU, Dir::kNone, "3.6", kBi},
    {25, "pitch_l_eyeball", U::kAU, Dir::kNone, "3.5", kBi},
    {26, "pitch_r_eyeball", U::kAU, Dir::kNone, "3.6", kBi},
    {27, "thrust_l_eyeball", U::kES, Dir::kForward, "3.5", kBi},
    {28, "thrust_r_eyeball", U::kES, Dir::kForward, "3.6", kBi},
    {29, "dilate_l_pupil", U::kIRISD, Dir::kNone, "3.5", kBi},
    {30, "dilate_r_pupil", U::kIRISD, Dir::kNone, "3.6", kBi},
    {31, "raise_l_i_eyebrow", U::kENS, Dir::kUp, "4.1", kBi},
    {32, "raise_r_i_eyebrow", U::kENS, Dir::kUp, "4.2", kBi},
    {33, "raise_l_m_eyebrow", U::kENS, Dir::kUp, "4.3", kBi},
    {34, "raise_r_m_eyebrow", U::kENS, Dir::kUp, "4.4", kBi},
    {35, "raise_l_o_eyebrow", U::kENS, Dir::kUp, "4.5", kBi},
    {36, "raise_r_o_eyebrow", U::kENS, Dir::kUp, "4.6", kBi},
    {37, "squeeze_l_eyebrow", U::kES, Dir::kRight, "4.1", kBi},
    {38, "squeeze_r_eyebrow", U::kES, Dir::kLeft, "4.2", kBi},
    {39, "puff_l_cheek", U::kES, Dir::kLeft, "5.1", kBi},
    {40, "puff_r_cheek", U::kES, Dir::kRight, "5.2", kBi},
    {41, "lift_l_cheek", U::kENS, Dir::kUp, "5.3", kUni},
    {42, "lift_r_cheek", U::kENS, Dir::kUp, "5.4", kUni},
    {43, "thrust_tongue_tip", U::kMW, Dir::kForward, "6.1", kBi},
    {44, "raise_tongue_tip", U::kMW, Dir::kUp, "6.1", kBi},
    {45, "shift_tongue_tip", U::kMW, Dir::kLeft, "6.1", kBi},
    {46, "raise_tongue", U::kMW, Dir::kUp, "6.2", kBi},
    {47, "tongue_roll", U::kAU, Dir::kNone, "6.3", kBi},
    {48, "head_pitch", U::kAU, Dir::kNone, "7.1", kBi},
    {49, "head_yaw", U::kAU, Dir::kNone, "7.1", kBi},
    {50, "head_roll", U::kAU, Dir::kNone, "7.1", kBi},
    {51, "lower_t_midlip_o", U::kMNS, Dir::kDown, "8.1", kBi},
    {52, "raise_b_midlip_o", U::kMNS, Dir::kUp, "8.2", kBi},
    {53, "stretch_l_cornerlip_o", U::kMW, Dir::kLeft, "8.3", kBi},
    {54, "stretch_r_cornerlip_o", U::kMW, Dir::kRight, "8.4", kBi},
    {55, "lower_t_lip_lm_o", U::kMNS, Dir::kDown, "8.5", kBi},
    {56, "lower_t_lip_rm_o", U::kMNS, Dir::kDown, "8.6", kBi},
    {57, "raise_b_lip_lm_o", U::kMNS, Dir::kUp, "8.7", kBi},
    {58, "raise_b_lip_rm_o", U::kMNS, Dir::kUp, "8.8", kBi},
    {59, "raise_l_cornerlip_o", U::kMNS, Dir::kUp, "8.3", kBi},
    {60, "raise_r_cornerlip_o", U::kMNS, Dir::kUp, "8.4", kBi},
    {61, "stretch_l_nose", U::kENS, Dir::kLeft, "9.1", kBi},
    {62, "stretch_r_nose", U::kENS, Dir::kRight, "9.2", kBi},
    {63, "raise_nose", U::kENS, Dir::kUp, "9.3", kBi},
    {64, "bend_nose", U::kENS, Dir::kRight, "9.3", kBi},
    {65, "raise_l_ear", U::kENS, Dir::kUp, "10.1", kBi},
    {66, "raise_r_ear", U::kENS, Dir::kUp, "10.2", kBi},
    {67, "pull_l_ear", U::kENS, Dir::kLeft, "10.3", kBi},
    {68, "pull_r_ear", U::kENS, Dir::kRight, "10.4", kBi},
}};

FapDefinition ToDefinition(const Row& row) {
  return FapDefinition{row.id, row.name, row.unit, ToVector(row.dir), row.feature_point, row.unidirectional};
}

bool IsMarkerFap(int id) { return (id >= 3 && id <= 18) || (id >= 31 && id <= 42) || (id >= 51 && id <= 60); }

const std::vector<FapDefinition>& AllDefinitions() {
  static const std::vector<FapDefinition> all = [] {
    std::vector<FapDefinition> definitions;
    for (const auto& row : kRows) definitions.push_back(ToDefinition(row));
    return definitions;
  }();
  return all;
}

}  // namespace

const char* ToString(FapUnit unit) {
  switch (unit) {
    case FapUnit::kMNS: return "MNS";
    case FapUnit::kMW: return "MW";
    case FapUnit::kENS: return "ENS";
    case FapUnit::kES: return "ES";
    case FapUnit::kIRISD: return "IRISD";
    case FapUnit::kAU: return "AU";
  }
  return "?";
}

const std::vector<FapDefinition>& MarkerFaps() {
  static const std::vector<FapDefinition> subset = [] {
    std::vector<FapDefinition> definitions;
    for (const auto& definition : AllDefinitions())
      if (IsMarkerFap(definition.id)) definitions.push_back(definition);
    return definitions;
  }();
  return subset;
}

std::vector<int> MarkerFapIds() {
  std::vector<int> ids;
  for (const auto& definition : MarkerFaps()) ids.push_back(definition.id);
  return ids;
}

int MarkerFapIndex(int id) {
  const auto& faps = MarkerFaps();
  for (int i = 0; i < static_cast<int>(faps.size()); ++i)
    if (faps[i].id == id) return i;
  return -1;
}

const FapDefinition* FindFap(int id) {
  // The table is dense from 3 to 68, so the id is the index + 3.
  if (id < 3 || id > 68) return nullptr;
  return &AllDefinitions()[static_cast<std::size_t>(id - 3)];
}

}  // namespace facecap::core
