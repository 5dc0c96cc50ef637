#include "tests/praat_support.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "core/io/file_util.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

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

std::string Bracketed(const std::string& text) {
  const std::size_t open = text.find('['), close = text.rfind(']');
  return open == std::string::npos || close == std::string::npos ? std::string() : text.substr(open + 1, close - open - 1);
}

double Number(const std::string& text) {
  double value = std::nan("");
  return io::ParseDouble(text, value) ? value : std::nan("");
}

}  // namespace

bool PraatOnPath() { return std::system("command -v praat >/dev/null 2>&1") == 0; }

core::Annotation PraatReads(const std::filesystem::path& file, std::string* report) {
  TempDir dir;
  WriteText(dir / "read.praat", kPraatReadScript);
  *report = RunCommand("praat --run " + Quote(dir / "read.praat") + " " + Quote(file)).second;
  core::Annotation grid;
  std::istringstream in(*report);
  std::string line;
  if (!std::getline(in, line) || line.rfind("tiers ", 0) != 0) return grid;
  while (std::getline(in, line)) {
    core::LabelTier tier;
    tier.kind = line.rfind("interval ", 0) == 0 ? core::TierKind::kInterval : core::TierKind::kPoint;
    tier.name = Bracketed(line);
    const std::size_t count = std::stoul(line.substr(line.find(' ') + 1));
    for (std::size_t k = 0; k < count && std::getline(in, line); ++k) {
      const std::size_t space = line.find(' ');
      if (tier.kind == core::TierKind::kInterval) {
        const std::size_t second = line.find(' ', space + 1);
        tier.intervals.push_back({Number(line.substr(0, space)), Number(line.substr(space + 1, second - space - 1)), Bracketed(line)});
      } else {
        tier.points.push_back({Number(line.substr(0, space)), Bracketed(line)});
      }
    }
    grid.tiers.push_back(std::move(tier));
  }
  return grid;
}

}  // namespace facecap::test
