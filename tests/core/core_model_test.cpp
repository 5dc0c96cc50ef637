#include <gtest/gtest.h>
TEST(Placeholder, core_model_test) { GTEST_SKIP(); }
