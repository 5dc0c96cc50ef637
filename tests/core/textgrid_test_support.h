#pragma once
// Shared by the TextGrid test files: grid comparison and seeded random grids.
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/annotation.h"
#include "core/io/textgrid.h"

namespace facecap::textgrid_test {

using core::Annotation;
using core::LabelTier;
using core::TierKind;
using io::TextGridStyle;

inline constexpr TextGridStyle kStyles[] = {TextGridStyle::kLong, TextGridStyle::kShort, TextGridStyle::kChronological};

inline void ExpectSame(const Annotation& a, const Annotation& b) {
  EXPECT_EQ(a.start_s, b.start_s);
  EXPECT_EQ(a.end_s, b.end_s);
  ASSERT_EQ(a.tiers.size(), b.tiers.size());
  for (std::size_t t = 0; t < a.tiers.size(); ++t) {
    const LabelTier &x = a.tiers[t], &y = b.tiers[t];
    SCOPED_TRACE("tier " + std::to_string(t + 1) + " " + x.name);
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.kind, y.kind);
    EXPECT_EQ(x.start_s, y.start_s);
    EXPECT_EQ(x.end_s, y.end_s);
    ASSERT_EQ(x.intervals.size(), y.intervals.size());
    for (std::size_t i = 0; i < x.intervals.size(); ++i) {
      EXPECT_EQ(x.intervals[i].start_s, y.intervals[i].start_s) << "interval " << i + 1;
      EXPECT_EQ(x.intervals[i].end_s, y.intervals[i].end_s) << "interval " << i + 1;
      EXPECT_EQ(x.intervals[i].label, y.intervals[i].label) << "interval " << i + 1;
    }
    ASSERT_EQ(x.points.size(), y.points.size());
    for (std::size_t i = 0; i < x.points.size(); ++i) {
      EXPECT_EQ(x.points[i].time_s, y.points[i].time_s) << "point " << i + 1;
      EXPECT_EQ(x.points[i].label, y.points[i].label) << "point " << i + 1;
    }
  }
}

// Labels that stress the string syntax: quotes, spaces, line breaks, IPA.
inline std::string RandomLabel(std::mt19937_64& rng, bool ascii_only) {
  static const std::vector<std::string> ascii = {"", "", "a", "sil", "sx \"q\"", "\"", "\"\"", "two words", "x!y",
                                                 "<exists>", "12", "-3", "line\nbreak", " lead", "trail "};
  static const std::vector<std::string> ipa = {"ɕ", "ʂ", "ø", "øː", "ɧ", "ʈʂ", "\"ɕ\" ø"};
  std::uniform_int_distribution<std::size_t> pick(0, ascii.size() + (ascii_only ? 0 : ipa.size()) - 1);
  const std::size_t k = pick(rng);
  return k < ascii.size() ? ascii[k] : ipa[k - ascii.size()];
}

// A grid whose interval tiers already cover their domain, so every style round-trips it exactly.
inline Annotation RandomGrid(std::mt19937_64& rng, bool ascii_only) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Annotation grid;
  grid.start_s = 0.0;
  grid.end_s = 0.5 + 3.0 * unit(rng);
  const int tier_count = 1 + static_cast<int>(rng() % 4);
  for (int t = 0; t < tier_count; ++t) {
    LabelTier tier;
    tier.name = t == 0 ? "phones" : (t == 1 ? "words ɕ" : "tier \"" + std::to_string(t) + "\"");
    if (ascii_only && t == 1) tier.name = "words";
    tier.kind = (rng() % 3 == 0) ? TierKind::kPoint : TierKind::kInterval;
    tier.start_s = grid.start_s;
    tier.end_s = grid.end_s;
    const int count = static_cast<int>(rng() % 12);
    std::vector<double> times;
    for (int k = 0; k < count; ++k) times.push_back(grid.end_s * unit(rng));
    std::sort(times.begin(), times.end());
    if (tier.kind == TierKind::kPoint) {
      for (double time : times) tier.points.push_back({time, RandomLabel(rng, ascii_only)});
    } else {
      double previous = grid.start_s;
      times.push_back(grid.end_s);
      for (double time : times) {
        if (time <= previous) continue;
        tier.intervals.push_back({previous, time, RandomLabel(rng, ascii_only)});
        previous = time;
      }
    }
    grid.tiers.push_back(std::move(tier));
  }
  return grid;
}

Annotation ReadReal(const std::filesystem::path& path) { return io::ReadTextGrid(path); }


}  // namespace facecap::textgrid_test
