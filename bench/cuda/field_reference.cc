// CPU reference outputs of the field on a fixed batch, and the comparison of a backend against
// them (docs/cuda.md; core/field/field_reference.h says what the batch and the passes are).
//
//   plantnerf_field_reference write FILE [--preset fast] [--samples 16384] [--seed 1]
//       runs the CPU field of the preset on the batch and writes FILE;
//   plantnerf_field_reference compare FILE [--device cuda] [--tolerance 1e-4]
//       rebuilds the field from FILE on the device, runs the same passes and prints, per output,
//       max |diff| / max |reference|; exit 0 when all are within the tolerance, 1 otherwise,
//       1 with a message when the device cannot be used.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "core/field/dual_head_field.h"
#include "core/field/field_backend.h"
#include "core/field/field_reference.h"
#include "core/train/presets.h"
#include "core/util/check.h"

namespace plantnerf {
namespace {

int Write(const std::string& path, const std::string& preset, int64_t samples, uint64_t seed) {
  const Json config = JsonGet<Json>(train::LoadPreset(preset), "field", preset, "a field section");
  FieldReference ref = MakeFieldReferenceInputs(config, seed, samples);
  DualHeadField field(DualHeadConfig::FromJson(config), seed);
  ref.config = field.Config();
  RunFieldReference(field, &ref);
  WriteFieldReference(ref, path);
  std::printf("wrote %s: %s field (%s), %lld samples, %zu touched table rows\n", path.c_str(),
              preset.c_str(), field.Type().c_str(), static_cast<long long>(samples),
              ref.table_rows.size());
  return 0;
}

int Compare(const std::string& path, const std::string& device_name, double tolerance) {
  const FieldReference expected = ReadFieldReference(path);
  const FieldDevice device = ParseFieldDevice(device_name, "--device");
  RequireFieldDevice(device, "--device " + device_name);
  auto field = PlaceField(std::make_unique<DualHeadField>(DualHeadConfig::FromJson(expected.config),
                                                          expected.seed),
                          device);
  if (DeviceOf(*field) != device)
    throw UserError(path, "the field of this file cannot run on " + device_name);
  FieldReference actual = expected;
  RunFieldReference(*field, &actual);
  std::string description;
  CudaDeviceAvailable(&description);
  std::printf("%s on %s%s: %lld samples, tolerance %.1e (max |diff| / max |reference|)\n",
              path.c_str(), device_name.c_str(),
              device == FieldDevice::kCuda ? (" (" + description + ")").c_str() : "",
              static_cast<long long>(expected.NumSamples()), tolerance);
  bool ok = true;
  for (const ReferenceDifference& d : CompareFieldReferences(expected, actual)) {
    const bool pass = d.relative <= tolerance;
    ok = ok && pass;
    std::printf("  %-28s %8lld  max|diff| %.3e  max|ref| %.3e  relative %.3e  %s\n",
                d.name.c_str(), static_cast<long long>(d.count), d.max_abs_diff, d.max_abs_ref,
                d.relative, pass ? "ok" : "FAIL");
  }
  std::printf("field reference: %s\n", ok ? "PASS" : "FAIL");
  return ok ? 0 : 1;
}

}  // namespace
}  // namespace plantnerf

int main(int argc, char** argv) {
  CLI::App app{"CPU reference outputs of the field, and the comparison of a backend against them"};
  app.require_subcommand(1);
  std::string path, preset = "fast", device = "cuda";
  int64_t samples = 16384;
  uint64_t seed = 1;
  double tolerance = 1e-4;
  CLI::App* write = app.add_subcommand("write", "Run the CPU field on the batch and write FILE");
  write->add_option("file", path, "Output file")->required();
  write->add_option("--preset", preset, "Preset whose field is used (fast, balanced)");
  write->add_option("--samples", samples, "Samples in the batch")->check(CLI::Range(32, 1 << 22));
  write->add_option("--seed", seed, "Seed of the parameters and the batch");
  CLI::App* compare = app.add_subcommand("compare", "Compare a device's run against FILE");
  compare->add_option("file", path, "Reference file")->required();
  compare->add_option("--device", device, "cpu or cuda");
  compare->add_option("--tolerance", tolerance, "Largest relative difference")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  try {
    if (write->parsed()) return plantnerf::Write(path, preset, samples, seed);
    return plantnerf::Compare(path, device, tolerance);
  } catch (const plantnerf::UserError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "internal error: %s\n", e.what());
    return 3;
  }
}
