// PLACEHOLDER — replaced by the real suite.
#include <gtest/gtest.h>
TEST(Placeholder, c3d_real_test) { GTEST_SKIP() << "not written yet"; }
