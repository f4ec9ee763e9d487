// Shared by the trainer tests: the sphere scene and the fast preset made cheaper.
#pragma once

#include <vector>

#include "core/train/presets.h"
#include "core/train/trainer.h"
#include "tests/core/train/synthetic_scene.h"

namespace plantnerf::train {

// A scene shared by the tests: 8 views of three spheres at 32×32 (view 0 held out).
inline const model::TrainingData& Scene() {
  static const model::TrainingData data =
      model::TrainingData::FromImages(scene::MakeSphereViews(8, 32), scene::SphereBounds(), {});
  return data;
}

// The fast preset made cheaper for tests: a coarser march and a short occupancy warm-up.
inline Json FastConfig(const model::TrainingData& data, Json overrides) {
  Json preset = LoadPreset("fast");
  preset["occupancy"]["warmup_updates"] = 2;
  preset["sampling"]["step_size"] = 0.015;
  preset["training"]["occupancy_update_interval"] = 8;
  preset["training"]["mse_warmup_steps"] = 100;
  if (!overrides.contains("threads")) overrides["threads"] = 2;
  if (!overrides.contains("eval_interval")) overrides["eval_interval"] = 0;
  if (!overrides.contains("batch_rays")) overrides["batch_rays"] = 512;
  return ResolveRunConfig(preset, overrides, data);
}

// The fine field's parameters, block by block.
inline std::vector<std::vector<float>> Params(Trainer& t) {
  std::vector<std::vector<float>> out;
  for (ParameterBlock* b : t.field().Parameters()) out.push_back(b->values);
  return out;
}

}  // namespace plantnerf::train
