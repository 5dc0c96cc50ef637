#include "tests/viewer/label_test_support.h"

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <vector>

#include <gtest/gtest.h>

#include "tests/test_support.h"

namespace facecap::test {

namespace fs = std::filesystem;
using core::Annotation;
using core::LabelTier;
using core::TierKind;

void ExpectPraatSees(const Annotation& held, const Annotation& seen, const std::string& report) {
  ASSERT_EQ(seen.tiers.size(), held.tiers.size()) << report.substr(0, 2000);
  for (std::size_t t = 0; t < held.tiers.size(); ++t) {
    const LabelTier& a = held.tiers[t];
    const LabelTier& b = seen.tiers[t];
    SCOPED_TRACE("tier " + a.name);
    EXPECT_EQ(b.name, a.name);
    EXPECT_EQ(b.kind, a.kind);
    ASSERT_EQ(b.points.size(), a.points.size());
    for (std::size_t k = 0; k < a.points.size(); ++k) {
      EXPECT_NEAR(b.points[k].time_s, a.points[k].time_s, 1e-9);
      EXPECT_EQ(b.points[k].label, a.points[k].label);
    }
    if (a.kind != TierKind::kInterval) continue;
    // Praat's tiers are covered: the writer fills gaps with empty intervals, so compare the
    // labelled intervals and the boundaries they have.
    std::vector<core::Interval> labelled_a, labelled_b;
    for (const auto& i : a.intervals) if (!i.label.empty()) labelled_a.push_back(i);
    for (const auto& i : b.intervals) if (!i.label.empty()) labelled_b.push_back(i);
    ASSERT_EQ(labelled_b.size(), labelled_a.size());
    for (std::size_t k = 0; k < labelled_a.size(); ++k) {
      EXPECT_NEAR(labelled_b[k].start_s, labelled_a[k].start_s, 1e-9);
      EXPECT_NEAR(labelled_b[k].end_s, labelled_a[k].end_s, 1e-9);
      EXPECT_EQ(labelled_b[k].label, labelled_a[k].label);
    }
  }
}

}  // namespace facecap::test
