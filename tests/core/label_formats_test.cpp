// PLACEHOLDER — replaced by the real suite.
#include <gtest/gtest.h>
TEST(Placeholder, label_formats_test) { GTEST_SKIP() << "not written yet"; }
