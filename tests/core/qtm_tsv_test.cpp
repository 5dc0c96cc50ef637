// PLACEHOLDER — replaced by the real suite.
#include <gtest/gtest.h>
TEST(Placeholder, qtm_tsv_test) { GTEST_SKIP() << "not written yet"; }
