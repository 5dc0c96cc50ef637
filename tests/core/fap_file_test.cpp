#include <gtest/gtest.h>
TEST(Placeholder, fap_file_test) { GTEST_SKIP(); }
