#pragma once
// Praat as the peer of the tests that write or analyse what Praat users open: whether Praat is
// there, and what `praat --run` reads from a label file.
#include <filesystem>
#include <string>

#include "core/annotation.h"

namespace facecap::test {

bool PraatOnPath();
// What Praat's "Read from file" makes of `file`: its tiers, their kinds and names, every
// interval's and point's times (as Praat prints them, which round-trip) and labels, but no time
// domains; Praat's report in `report`. No tiers when Praat could not read the file. Labels with
// line breaks do not survive the line-based report.
core::Annotation PraatReads(const std::filesystem::path& file, std::string* report);

}  // namespace facecap::test
