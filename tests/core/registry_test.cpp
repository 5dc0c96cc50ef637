#include <gtest/gtest.h>
TEST(Placeholder, registry_test) { GTEST_SKIP(); }
