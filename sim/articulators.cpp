#include "sim/articulators.h"

#include <map>

namespace facecap::sim {

const char* ArticulatorName(int articulator) {
  static const char* names[kArticulatorCount] = {"jaw_open",    "lip_spread",   "lip_round",  "upper_lip_raise",
                                                 "lower_lip_raise", "lip_press", "corner_lift", "brow_raise",
                                                 "brow_squeeze", "cheek_lift",  "nose_wrinkle"};
  return articulator >= 0 && articulator < kArticulatorCount ? names[articulator] : "?";
}

VisemeTargets VisemeTargets::ForClasses(const std::vector<std::string>& class_names) {
  // {jaw, spread, round, upper raise, lower raise, press} in mm, then dominance magnitude.
  // Values are plausible adult articulation amplitudes, not measurements: the simulator needs
  // classes that differ the way Swedish visemes do (spread i:, rounded y: u: o:, open A:, closed p b m).
  struct Row {
    double jaw, spread, round, upper, lower, press, dominance;
  };
  static const std::map<std::string, Row> table = {
      {"sil", {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3}},  {"PBM", {1.0, 0.0, 0.0, 0.0, 0.0, 3.0, 1.0}},
      {"FV", {3.0, 0.5, 0.0, 1.0, 2.5, 0.0, 0.9}},   {"TDN", {4.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.5}},
      {"S", {2.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.7}},    {"L", {5.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.4}},
      {"R", {5.0, 0.5, 0.5, 0.0, 0.0, 0.0, 0.4}},    {"RETRO", {4.0, 0.5, 0.5, 0.0, 0.0, 0.0, 0.5}},
      {"SJ", {3.0, -1.0, 4.0, 0.5, 0.0, 0.0, 0.8}},  {"TJ", {3.0, 1.5, 1.0, 0.0, 0.0, 0.0, 0.7}},
      {"J", {3.0, 2.5, 0.0, 0.0, 0.0, 0.0, 0.6}},    {"KGN", {5.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.3}},
      {"H", {6.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1}},    {"II", {3.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.7}},
      {"IE", {4.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.6}},   {"EE", {7.0, 2.5, 0.0, 0.0, 0.0, 0.0, 0.6}},
      {"YY", {3.0, -1.0, 4.0, 0.0, 0.0, 0.0, 0.8}},  {"UH", {3.0, -0.5, 3.0, 0.0, 0.0, 0.0, 0.7}},
      {"OE", {5.0, 0.0, 2.5, 0.0, 0.0, 0.0, 0.6}},   {"UU", {3.0, -1.5, 5.0, 0.0, 0.0, 0.0, 0.9}},
      {"OU", {4.0, -1.0, 4.5, 0.0, 0.0, 0.0, 0.8}},  {"AO", {7.0, -0.5, 3.0, 0.0, 0.0, 0.0, 0.6}},
      {"AA", {10.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.7}},  {"A", {9.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.6}},
      {"SCHWA", {4.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.2}},
  };
  VisemeTargets targets;
  for (const auto& name : class_names) {
    auto it = table.find(name);
    const Row row = it != table.end() ? it->second : table.at("SCHWA");
    ArticulatorVector value{};
    value[kJawOpen] = row.jaw;
    value[kLipSpread] = row.spread;
    value[kLipRound] = row.round;
    value[kUpperLipRaise] = row.upper;
    value[kLowerLipRaise] = row.lower;
    value[kLipPress] = row.press;
    targets.target.push_back(value);
    targets.dominance.push_back(row.dominance);
  }
  return targets;
}

EmotionStyle EmotionStyle::For(core::Emotion emotion) {
  EmotionStyle style;
  switch (emotion) {
    case core::Emotion::kNeutral: break;
    case core::Emotion::kHappy:
      style.offset[kLipSpread] = 4.0;
      style.offset[kCornerLift] = 4.0;
      style.offset[kCheekLift] = 3.0;
      style.words_per_minute = 175;
      style.pitch = 62;
      style.pitch_range = 70;
      break;
    case core::Emotion::kSad:
      style.articulation_gain = 0.6;
      style.time_constant_scale = 1.5;
      style.offset[kCornerLift] = -2.0;
      style.offset[kBrowSqueeze] = 1.5;
      style.offset[kLipSpread] = -1.0;
      style.words_per_minute = 125;
      style.pitch = 40;
      style.pitch_range = 25;
      break;
    case core::Emotion::kSurprised:
      style.articulation_gain = 1.1;
      style.offset[kBrowRaise] = 6.0;
      style.offset[kJawOpen] = 3.0;
      style.words_per_minute = 165;
      style.pitch = 70;
      style.pitch_range = 80;
      break;
    case core::Emotion::kDisgusted:
      style.articulation_gain = 0.85;
      style.offset[kUpperLipRaise] = 2.5;
      style.offset[kNoseWrinkle] = 2.0;
      style.offset[kBrowSqueeze] = 2.0;
      style.offset[kBrowRaise] = -1.5;
      style.offset[kCornerLift] = -1.0;
      style.words_per_minute = 145;
      style.pitch = 45;
      break;
    case core::Emotion::kAfraid:
      style.articulation_gain = 0.9;
      style.offset[kBrowRaise] = 4.0;
      style.offset[kBrowSqueeze] = 2.0;
      style.offset[kLipSpread] = 2.0;
      style.offset[kJawOpen] = 1.0;
      style.time_constant_scale = 0.85;
      style.words_per_minute = 185;
      style.pitch = 66;
      style.pitch_range = 40;
      break;
    case core::Emotion::kAngry:
      style.articulation_gain = 1.2;
      style.jaw_gain = 1.35;
      style.offset[kBrowRaise] = -3.0;
      style.offset[kBrowSqueeze] = 3.0;
      style.stress_brow_mm = 4.0;
      style.words_per_minute = 170;
      style.pitch = 55;
      style.pitch_range = 85;
      break;
  }
  return style;
}

ArticulatorVector ArticulatorTimeConstants() {
  ArticulatorVector tau{};
  tau[kJawOpen] = 0.035;
  tau[kLipSpread] = 0.040;
  tau[kLipRound] = 0.050;
  tau[kUpperLipRaise] = 0.030;
  tau[kLowerLipRaise] = 0.030;
  tau[kLipPress] = 0.020;
  tau[kCornerLift] = 0.080;
  tau[kBrowRaise] = 0.060;
  tau[kBrowSqueeze] = 0.080;
  tau[kCheekLift] = 0.080;
  tau[kNoseWrinkle] = 0.080;
  return tau;
}

namespace {

// Displacement per unit articulator at a feature point: {x, y, z} in the MPEG-4 head frame
// (+x face's left, +y up, +z forward). Left/right pairs mirror in x.
struct BasisEntry {
  const char* feature_point;
  int articulator;
  double x, y, z;
};

constexpr BasisEntry kBasis[] = {
    // Jaw: chin and lower lip follow the mandible's rotation (down and slightly back).
    {"2.1", kJawOpen, 0, -1.0, -0.30}, {"2.10", kJawOpen, 0, -0.9, -0.25}, {"8.2", kJawOpen, 0, -0.85, -0.15},
    {"8.7", kJawOpen, 0, -0.75, -0.12}, {"8.8", kJawOpen, 0, -0.75, -0.12}, {"8.3", kJawOpen, 0, -0.40, -0.10},
    {"8.4", kJawOpen, 0, -0.40, -0.10}, {"2.13", kJawOpen, 0, -0.45, -0.15}, {"2.14", kJawOpen, 0, -0.45, -0.15},
    {"5.3", kJawOpen, 0, -0.10, 0}, {"5.4", kJawOpen, 0, -0.10, 0},
    // Spread: corners outward and back, lip sides follow.
    {"8.3", kLipSpread, 1.0, 0, -0.25}, {"8.4", kLipSpread, -1.0, 0, -0.25}, {"8.5", kLipSpread, 0.5, 0, -0.1},
    {"8.6", kLipSpread, -0.5, 0, -0.1}, {"8.7", kLipSpread, 0.5, 0, -0.1}, {"8.8", kLipSpread, -0.5, 0, -0.1},
    // Rounding: lips forward, corners inward.
    {"8.1", kLipRound, 0, -0.1, 1.0}, {"8.2", kLipRound, 0, 0.2, 1.0}, {"8.3", kLipRound, -0.8, 0, 0.3},
    {"8.4", kLipRound, 0.8, 0, 0.3}, {"8.5", kLipRound, -0.4, 0, 0.8}, {"8.6", kLipRound, 0.4, 0, 0.8},
    {"8.7", kLipRound, -0.4, 0, 0.8}, {"8.8", kLipRound, 0.4, 0, 0.8},
    {"8.1", kUpperLipRaise, 0, 1.0, 0.1}, {"8.5", kUpperLipRaise, 0, 0.8, 0.05}, {"8.6", kUpperLipRaise, 0, 0.8, 0.05},
    {"8.2", kLowerLipRaise, 0, 1.0, -0.4}, {"8.7", kLowerLipRaise, 0, 0.8, -0.3}, {"8.8", kLowerLipRaise, 0, 0.8, -0.3},
    // Press: lips towards each other.
    {"8.1", kLipPress, 0, -0.5, 0.1}, {"8.2", kLipPress, 0, 0.6, 0.1}, {"8.5", kLipPress, 0, -0.4, 0},
    {"8.6", kLipPress, 0, -0.4, 0}, {"8.7", kLipPress, 0, 0.5, 0}, {"8.8", kLipPress, 0, 0.5, 0},
    // Smile: corners up and out, cheeks lift.
    {"8.3", kCornerLift, 0.3, 1.0, -0.2}, {"8.4", kCornerLift, -0.3, 1.0, -0.2}, {"5.3", kCornerLift, 0.1, 0.5, 0.1},
    {"5.4", kCornerLift, -0.1, 0.5, 0.1},
    // Brows: inner 4.1/4.2, middle 4.3/4.4, outer 4.5/4.6.
    {"4.1", kBrowRaise, 0, 1.0, 0}, {"4.2", kBrowRaise, 0, 1.0, 0}, {"4.3", kBrowRaise, 0, 1.0, 0.05},
    {"4.4", kBrowRaise, 0, 1.0, 0.05}, {"4.5", kBrowRaise, 0, 0.8, 0}, {"4.6", kBrowRaise, 0, 0.8, 0},
    {"4.1", kBrowSqueeze, -1.0, -0.3, 0.1}, {"4.2", kBrowSqueeze, 1.0, -0.3, 0.1}, {"4.3", kBrowSqueeze, -0.5, -0.2, 0},
    {"4.4", kBrowSqueeze, 0.5, -0.2, 0},
    {"5.1", kCheekLift, 0.1, 0.6, 0.2}, {"5.2", kCheekLift, -0.1, 0.6, 0.2}, {"5.3", kCheekLift, 0, 1.0, 0.2},
    {"5.4", kCheekLift, 0, 1.0, 0.2},
    {"9.1", kNoseWrinkle, 0, 1.0, 0}, {"9.2", kNoseWrinkle, 0, 1.0, 0}, {"9.3", kNoseWrinkle, 0, 0.3, 0},
    {"8.1", kNoseWrinkle, 0, 0.3, 0},
};

}  // namespace

FaceShapeBasis::FaceShapeBasis(const core::MarkerLayout& layout)
    : basis_(Eigen::MatrixXd::Zero(3 * layout.size(), kArticulatorCount)) {
  for (const auto& entry : kBasis) {
    const int marker = layout.FindFeaturePoint(entry.feature_point);
    if (marker < 0 || layout.markers[static_cast<std::size_t>(marker)].role != core::MarkerRole::kFacial) continue;
    basis_.block<3, 1>(3 * marker, entry.articulator) += Eigen::Vector3d(entry.x, entry.y, entry.z);
  }
}

Eigen::VectorXd FaceShapeBasis::Displacement(const ArticulatorVector& values) const {
  return basis_ * Eigen::Map<const Eigen::VectorXd>(values.data(), kArticulatorCount);
}

}  // namespace facecap::sim
