#pragma once
// Shared by the label suites: Praat itself (`praat --run`) reading a label file, and comparing what
// it read with what the studio holds.
#include <filesystem>
#include <string>

#include "core/annotation.h"

namespace facecap::test {

bool PraatOnPath();
// What Praat reads from `file` (tiers, their kinds and names, every interval's and point's times
// and label; no domains), with its report in `report`; no tiers when Praat could not read it.
core::Annotation PraatReads(const std::filesystem::path& file, std::string* report);
// gtest expectations: the same tiers (names, kinds), the same points, and the same labelled
// intervals (Praat's tiers are covered, so empty gap intervals are not compared), times to 1 ns.
void ExpectPraatSees(const core::Annotation& held, const core::Annotation& seen, const std::string& report);

}  // namespace facecap::test
