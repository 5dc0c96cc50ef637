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

namespace {

std::string RunCommand(const std::string& command) {
  std::string output;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return output;
  char buffer[4096];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) output.append(buffer, n);
  ::pclose(pipe);
  return output;
}

// Prints "tiers N", then per tier "interval|point COUNT [name]" and each entry's times and label.
constexpr const char* kPraatReadScript = R"(form Read
    sentence path
endform
Read from file: path$
n = Get number of tiers
writeInfoLine: "tiers ", n
for i to n
    name$ = Get tier name: i
    interval = Is interval tier: i
    if interval
        count = Get number of intervals: i
        appendInfoLine: "interval ", count, " [", name$, "]"
        for j to count
            label$ = Get label of interval: i, j
            t1 = Get start time of interval: i, j
            t2 = Get end time of interval: i, j
            appendInfoLine: t1, " ", t2, " [", label$, "]"
        endfor
    else
        count = Get number of points: i
        appendInfoLine: "point ", count, " [", name$, "]"
        for j to count
            label$ = Get label of point: i, j
            t = Get time of point: i, j
            appendInfoLine: t, " [", label$, "]"
        endfor
    endif
endfor
)";

}  // namespace

bool PraatOnPath() { return std::system("command -v praat >/dev/null 2>&1") == 0; }

Annotation PraatReads(const fs::path& file, std::string* report) {
  TempDir dir;
  WriteText(dir / "read.praat", kPraatReadScript);
  *report = RunCommand("praat --run '" + (dir / "read.praat").string() + "' '" + file.string() + "'");
  Annotation grid;
  std::istringstream in(*report);
  std::string line;
  if (!std::getline(in, line) || line.rfind("tiers ", 0) != 0) return grid;
  const auto bracketed = [](const std::string& text) {
    const std::size_t open = text.find('['), close = text.rfind(']');
    return open == std::string::npos || close == std::string::npos ? std::string() : text.substr(open + 1, close - open - 1);
  };
  while (std::getline(in, line)) {
    LabelTier tier;
    tier.kind = line.rfind("interval ", 0) == 0 ? TierKind::kInterval : TierKind::kPoint;
    tier.name = bracketed(line);
    const std::size_t count = std::stoul(line.substr(line.find(' ') + 1));
    for (std::size_t k = 0; k < count && std::getline(in, line); ++k) {
      std::istringstream fields(line);
      double a = 0, b = 0;
      if (tier.kind == TierKind::kInterval) {
        fields >> a >> b;
        tier.intervals.push_back({a, b, bracketed(line)});
      } else {
        fields >> a;
        tier.points.push_back({a, bracketed(line)});
      }
    }
    grid.tiers.push_back(std::move(tier));
  }
  return grid;
}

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
