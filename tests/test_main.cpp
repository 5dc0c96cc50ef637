// Shared gtest main: every test binary is seeded and prints its seed, so a failure can be replayed
// with FACECAP_TEST_SEED=<seed>.
#include <cstdio>
#include <cstdlib>

#include <gtest/gtest.h>

#include "tests/test_support.h"

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  if (const char* seed = std::getenv("FACECAP_TEST_SEED")) facecap::test::SetSeed(std::strtoull(seed, nullptr, 10));
  std::printf("facecap test seed: %llu (set FACECAP_TEST_SEED to replay)\n",
              static_cast<unsigned long long>(facecap::test::Seed()));
  return RUN_ALL_TESTS();
}
