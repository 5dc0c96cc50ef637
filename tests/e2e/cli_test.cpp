#include <gtest/gtest.h>
TEST(Placeholder, Cli) { GTEST_SKIP(); }
