// The global `--device cpu|cuda` flag of the CLI (core/field/field_backend.h): a bad value and an
// unusable device stop before the command runs, exit 1, with a message naming the flag and value.
#include <gtest/gtest.h>

#include <string>

#include "core/field/field_backend.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {

using testing::RunPlantnerf;
using testing::TempDir;

TEST(DeviceCli, UnknownDeviceIsAUserError) {
  TempDir dir;
  const auto r = RunPlantnerf("--device tpu info '" + dir.path().string() + "'");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--device"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("tpu"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("cpu or cuda"), std::string::npos) << r.output;
}

TEST(DeviceCli, CudaWithoutAGpuIsAUserError) {
  if (CudaDeviceAvailable(nullptr)) GTEST_SKIP() << "a CUDA device is present";
  TempDir dir;
  const auto r = RunPlantnerf("info '" + dir.path().string() + "' --device cuda");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--device cuda"), std::string::npos) << r.output;
  EXPECT_TRUE(r.output.find("no CUDA backend") != std::string::npos ||
              r.output.find("no usable CUDA device") != std::string::npos)
      << r.output;
}

TEST(DeviceCli, CpuRunsTheCommand) {
  TempDir dir;  // an empty folder: `info` itself fails, naming the folder, not the device
  const auto r = RunPlantnerf("--device cpu info '" + dir.path().string() + "'");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(r.output.find("--device"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(dir.path().filename().string()), std::string::npos) << r.output;
}

}  // namespace
}  // namespace plantnerf
