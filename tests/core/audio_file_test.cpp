#include <gtest/gtest.h>
TEST(Placeholder, audio_file_test) { GTEST_SKIP(); }
