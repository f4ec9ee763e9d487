// The device seam (core/field/field_backend.h) and the reference batch used to compare backends
// (core/field/field_reference.h). These run on every build; the CUDA comparisons themselves are in
// cuda_field_test.cc (CUDA builds, skipped without a GPU).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

#include "core/field/dual_head_field.h"
#include "core/field/field_backend.h"
#include "core/field/field_reference.h"
#include "core/util/check.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {

Json SmallHashConfig() {
  return Json{{"otype", "HashGridField"},
              {"encoding",
               {{"n_levels", 6},
                {"log2_hashmap_size", 12},
                {"base_resolution", 4},
                {"max_resolution", 64},
                {"init_scale", 0.5}}},
              {"trunk", {{"n_neurons", 32}}},
              {"color_mlp", {{"n_neurons", 32}}},
              {"dropout", 0.2}};
}

FieldReference CpuReference(int64_t n) {
  FieldReference ref = MakeFieldReferenceInputs(SmallHashConfig(), 7, n);
  DualHeadField field(DualHeadConfig::FromJson(ref.config), ref.seed);
  RunFieldReference(field, &ref);
  return ref;
}

TEST(FieldBackend, DeviceNamesRoundTrip) {
  for (FieldDevice d : {FieldDevice::kCpu, FieldDevice::kCuda})
    EXPECT_EQ(ParseFieldDevice(FieldDeviceName(d), "--device"), d);
  EXPECT_EQ(FieldDeviceName(FieldDevice::kCpu), "cpu");
  EXPECT_EQ(FieldDeviceName(FieldDevice::kCuda), "cuda");
}

TEST(FieldBackend, UnknownDeviceNamesTheValue) {
  try {
    ParseFieldDevice("gpu", "--device");
    FAIL() << "no error";
  } catch (const UserError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("--device"), std::string::npos) << what;
    EXPECT_NE(what.find("gpu"), std::string::npos) << what;
    EXPECT_NE(what.find("cpu or cuda"), std::string::npos) << what;
  }
}

TEST(FieldBackend, CpuIsTheDefaultWithoutAGpu) {
  EXPECT_EQ(CurrentFieldDevice(), FieldDevice::kCpu);  // nothing selected in this process
  std::string why;
  const bool gpu = CudaDeviceAvailable(&why);
  EXPECT_FALSE(why.empty());
  if (!CudaBackendBuilt()) {
    EXPECT_FALSE(gpu);
  }
  EXPECT_EQ(DefaultFieldDevice(), gpu ? FieldDevice::kCuda : FieldDevice::kCpu);
  EXPECT_NO_THROW(RequireFieldDevice(FieldDevice::kCpu, "--device cpu"));
  auto field = MakeField(SmallHashConfig(), 3);
  EXPECT_EQ(DeviceOf(*field), FieldDevice::kCpu);
  EXPECT_NE(dynamic_cast<DualHeadField*>(field.get()), nullptr);
}

TEST(FieldBackend, CudaWithoutAGpuIsAClearError) {
  if (CudaDeviceAvailable(nullptr)) GTEST_SKIP() << "a CUDA device is present";
  try {
    RequireFieldDevice(FieldDevice::kCuda, "--device cuda");
    FAIL() << "no error";
  } catch (const UserError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("--device cuda"), std::string::npos) << what;
    EXPECT_NE(what.find(CudaBackendBuilt() ? "no usable CUDA device" : "PLANTNERF_CUDA=ON"),
              std::string::npos)
        << what;
  }
  EXPECT_THROW(SetFieldDevice(FieldDevice::kCuda), InvariantError);
  EXPECT_EQ(CurrentFieldDevice(), FieldDevice::kCpu);
}

TEST(FieldReference, CpuRunsAreIdentical) {
  const FieldReference a = CpuReference(256);
  const FieldReference b = CpuReference(256);
  const auto diffs = CompareFieldReferences(a, b);
  ASSERT_GE(diffs.size(), 14u);  // off, train, mc outputs, density, three gradients, rows
  for (const auto& d : diffs) EXPECT_EQ(d.relative, 0.0) << d.name;
  EXPECT_FALSE(a.table_rows.empty());
  EXPECT_EQ(a.arrays.at("train.grad.hash_grid.table").size(), 2 * a.table_rows.size());
  // The samples differ from each other (so a wrong encoding shows), and the three passes differ
  // (dropout acts, so comparing them would catch a mixed-up mask).
  const auto& sigma = a.arrays.at("off.sigma");
  const auto [lo, hi] = std::minmax_element(sigma.begin(), sigma.end());
  EXPECT_GT(*hi, 2.0f * *lo);
  EXPECT_NE(a.arrays.at("off.rgb"), a.arrays.at("train.rgb"));
  EXPECT_NE(a.arrays.at("off.rgb"), a.arrays.at("mc.rgb"));
}

TEST(FieldReference, FileRoundTrip) {
  testing::TempDir dir;
  const FieldReference ref = CpuReference(128);
  WriteFieldReference(ref, dir / "ref.bin");
  const FieldReference back = ReadFieldReference(dir / "ref.bin");
  EXPECT_EQ(back.config, ref.config);
  EXPECT_EQ(back.seed, ref.seed);
  EXPECT_EQ(back.annealing, ref.annealing);
  EXPECT_EQ(back.arrays, ref.arrays);
  EXPECT_EQ(back.table_rows, ref.table_rows);
  // A field rebuilt from the file's config and seed reproduces it.
  FieldReference rerun = back;
  DualHeadField field(DualHeadConfig::FromJson(back.config), back.seed);
  RunFieldReference(field, &rerun);
  for (const auto& d : CompareFieldReferences(back, rerun)) EXPECT_EQ(d.relative, 0.0) << d.name;
}

TEST(FieldReference, ComparisonSeesADifference) {
  const FieldReference ref = CpuReference(128);
  FieldReference other = ref;
  other.arrays["train.grad.trunk"][5] += 1e-2f;
  other.table_rows.pop_back();
  bool grad_flagged = false, rows_flagged = false;
  for (const auto& d : CompareFieldReferences(ref, other)) {
    if (d.name == "train.grad.trunk") grad_flagged = d.relative > 1e-4;
    if (d.name == "train.grad.rows") rows_flagged = std::isinf(d.relative);
    if (d.name == "off.sigma") {
      EXPECT_EQ(d.relative, 0.0);
    }
  }
  EXPECT_TRUE(grad_flagged);
  EXPECT_TRUE(rows_flagged);
}

TEST(FieldReference, BadFilesAreUserErrors) {
  testing::TempDir dir;
  {
    std::ofstream(dir / "junk.bin") << "hello\n{}\n";
  }
  try {
    ReadFieldReference(dir / "junk.bin");
    FAIL() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("junk.bin"), std::string::npos) << e.what();
  }
  WriteFieldReference(CpuReference(64), dir / "ref.bin");
  std::string bytes;
  {
    std::ifstream in(dir / "ref.bin", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  {
    std::ofstream(dir / "cut.bin", std::ios::binary) << bytes.substr(0, bytes.size() - 100);
  }
  EXPECT_THROW(ReadFieldReference(dir / "cut.bin"), UserError);
}

}  // namespace
}  // namespace plantnerf
