// gtest main with a fixed seed: test order shuffling (when asked for) and every test's Rng are
// reproducible. Progress output is silenced so test logs stay readable.
#include <gtest/gtest.h>

#include "core/util/progress.h"
#include "tests/testing.h"

int main(int argc, char** argv) {
  ::testing::GTEST_FLAG(random_seed) = static_cast<int>(plantnerf::testing::kTestSeed % 99999);
  ::testing::InitGoogleTest(&argc, argv);
  plantnerf::SetDefaultProgressOutput(plantnerf::ProgressOutput::kSilent);
  return RUN_ALL_TESTS();
}
