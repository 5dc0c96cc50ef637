// PLACEHOLDER — replaced by the real suite.
#include <gtest/gtest.h>
TEST(Placeholder, trc_test) { GTEST_SKIP() << "not written yet"; }
