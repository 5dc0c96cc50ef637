#include <gtest/gtest.h>
TEST(Placeholder, file_util_test) { GTEST_SKIP(); }
