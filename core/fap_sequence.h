#pragma once
// An MPEG-4 facial animation parameter stream: per frame a mask of which of the 68 FAPs are sent
// and their values (FAPU units; AU for rotations). FAP 1 (viseme) and FAP 2 (expression) are
// compound and carry their own token groups.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace facecap::core {

inline constexpr int kFapCount = 68;

// FAP 1: viseme_select1, viseme_select2, viseme_blend, viseme_def.
using VisemeFap = std::array<int, 4>;
// FAP 2: expression_select1, expression_intensity1, expression_select2, expression_intensity2,
// init_face, expression_def.
using ExpressionFap = std::array<int, 6>;

class FapSequence {
 public:
  FapSequence() = default;
  FapSequence(std::int64_t frames, double rate);

  std::int64_t frame_count() const { return values.rows(); }
  // Whether FAP `fap` (1-based, as in the standard) is sent in `frame`.
  bool IsSent(std::int64_t frame, int fap) const { return mask(frame, fap - 1) != 0; }
  double Value(std::int64_t frame, int fap) const { return values(frame, fap - 1); }
  void Set(std::int64_t frame, int fap, double value);

  std::string name;
  double fps = 25.0;
  // frames × 68; column j is FAP j+1. Unsent entries hold 0. Columns 0 and 1 are unused (see below).
  Eigen::Matrix<double, Eigen::Dynamic, kFapCount, Eigen::RowMajor> values;
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, kFapCount, Eigen::RowMajor> mask;
  std::vector<VisemeFap> viseme;          // one per frame; meaningful where FAP 1 is sent
  std::vector<ExpressionFap> expression;  // one per frame; meaningful where FAP 2 is sent
  std::vector<std::string> comments;      // leading '#' lines, without the '#'
};

}  // namespace facecap::core
