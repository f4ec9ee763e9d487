// Presets (with "parent" chains), as `plantnerf train --preset file.json` resolves them.
#include "core/field/dual_head_field.h"
#include "core/train/presets.h"
#include "core/train/trainer.h"
#include "tests/core/train/synthetic_scene.h"
#include "tests/fuzz/fuzz_targets.h"

namespace plantnerf::fuzz {
namespace fs = std::filesystem;

// A preset as `plantnerf train --preset file.json` reads it: the parent chain (other sections
// of the input are files beside it, e.g. "=== base.json"; a built-in name such as "fast" loads
// the real preset), the training options with the command line's overrides (as PrepareTraining
// resolves them), then ResolveRunConfig on a tiny in-memory scene (sampling, occupancy grid,
// field capacity rule, scene box) and the field config(s) the trainer would build.
int FuzzPreset(const uint8_t* data, size_t size) {
  QuietLogs();
  static const model::TrainingData scene = model::TrainingData::FromImages(
      train::scene::MakeSphereViews(2, 4), train::scene::SphereBounds(), {});
  const fs::path& dir = ScratchDir("preset");
  WriteSections(dir, SplitSections({reinterpret_cast<const char*>(data), size}, "preset.json"));
  RunReader([&] {
    const Json preset = train::LoadPreset((dir / "preset.json").string());
    const Json overrides = {{"threads", 1}};
    const Json config = train::ResolveRunConfig(preset, overrides, scene);
    (void)DualHeadConfig::FromJson(config.at("field"));
    if (config.contains("coarse_field")) (void)DualHeadConfig::FromJson(config.at("coarse_field"));
  });
  return 0;
}

}  // namespace plantnerf::fuzz
