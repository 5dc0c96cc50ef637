#pragma once
// Shared by the label suites: Praat itself (`praat --run`) reading a label file, and comparing what
// it read with what the studio holds.
#include <filesystem>
#include <string>

#include "core/annotation.h"
#include "tests/praat_support.h"  // PraatOnPath, PraatReads

namespace facecap::test {

// gtest expectations: the same tiers (names, kinds), the same points, and the same labelled
// intervals (Praat's tiers are covered, so empty gap intervals are not compared), times to 1 ns.
void ExpectPraatSees(const core::Annotation& held, const core::Annotation& seen, const std::string& report);

}  // namespace facecap::test
