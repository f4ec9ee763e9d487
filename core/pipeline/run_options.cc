// RunOptions declared once: one table gives IsValid, ToJson, UpdateFromJson (manifests) and the
// flags of `plantnerf run`. Two manifest conveniences are read before the table: "time_budget"
// ("3m" or seconds, stored as time_budget_s) and a "background" given as the text "r,g,b".
#include <fmt/format.h>

#include "core/pipeline/runner.h"
#include "core/pipeline/train_stage.h"
#include "core/train/train_options.h"
#include "core/util/duration.h"

namespace plantnerf::pipeline {
namespace fs = std::filesystem;
namespace {

using T = RunOptions;

OptionTable<RunOptions> MakeTable() {
  namespace r = rules;
  return OptionTable<T>()
      .Add("input", &T::input, r::Any<fs::path>(), "video, image folder or dataset with poses")
      .Add("preset", &T::preset, r::NonEmpty(), "field preset: fast, balanced, paper or a .json path",
           "--preset")
      .Add("n", &T::num_frames, r::InRange(3, 100'000),
           "frames to select (video / image folder input)", "-n,--n")
      .Add("strategy", &T::strategy, r::OneOf({"visar", "uniform"}),
           "frame selection: visar (scores + NMS) or uniform (evenly spaced)", "--strategy")
      .Add("time_budget_s", &T::time_budget_s, r::InRange(0.0, 1e7),
           "training wall-clock budget in seconds; 0: the preset's iterations only")
      .Add("iters", &T::iterations, r::NonNegative<int64_t>(100'000'000),
           "training iterations; 0: the preset's", "--iters")
      .Add("poses_from", &T::poses_from, r::Any<fs::path>(),
           "import known poses from this dataset instead of running COLMAP", "--poses-from")
      .Add("calibration", &T::calibration, r::Any<fs::path>(),
           "calibration store to apply (plantnerf calibrate output); empty: none",
           "--calibration")
      .Add("alpha", &T::alpha, {[](double v) { return v > 0 && v < 1; }, "must lie in (0, 1)"},
           "miscoverage level α of the mesh filter", "--alpha")
      .Add("background", &T::background,
           {[](const std::vector<double>& v) {
              if (v.empty()) return true;
              if (v.size() != 3) return false;
              for (double c : v) {
                if (!(c >= 0 && c <= 1)) return false;
              }
              return true;
            },
            "must be empty or r,g,b each in [0, 1]"},
           "training background r,g,b; empty: the preset's, else the images' border colour", "--background")
      .Add("downscale", &T::downscale, r::InRange(0, 64),
           "downscale images for training by this factor; 0: automatic (longer side ≤ 640 px, "
           "≤ 480 px under a time budget < 10 min)", "--downscale")
      .Add("holdout_every", &T::holdout_every, r::InRange(1, 100'000),
           "hold out frame i when i % N == 0 (the maps and calibration use held-out views)",
           "--holdout-every")
      .Add("K", &T::uncertainty_passes, r::InRange(2, 256),
           "MC-Dropout passes of the uncertainty maps", "--K")
      .Add("mesh_resolution", &T::mesh_resolution,
           {[](int v) { return v == 0 || (v >= 16 && v <= 1024); }, "must be 0 or lie in [16, 1024]"},
           "marching-cubes grid points along the plant box's longest side; 0: automatic (one "
           "training pixel at the plant)", "--mesh-resolution")
      .Add("guide_passes", &T::guide_passes, r::InRange(2, 256),
           "MC-Dropout passes per guidance view", "--guide-passes")
      .Add("guide_size", &T::guide_size, r::InRange(4, 2048),
           "guidance virtual view size in pixels", "--guide-size")
      .Add("from", &T::from_stage, r::Any<std::string>(),
           "rerun this stage and every later one (select, pose, masks, train, uncertainty, "
           "calibration, mesh, guide, report)",
           "--from")
      .Add("to", &T::to_stage, r::Any<std::string>(), "stop after this stage", "--to")
      .Add("force", &T::force, r::Any<bool>(), "rerun every stage, even those that are up to date",
           "--force")
      .Add("checkpoint_minutes", &T::checkpoint_minutes, r::InRange(0.0, 1e6),
           "also write a training checkpoint every this many minutes; 0: by steps only",
           "--checkpoint-minutes")
      .AddCheck([](const T& o, std::string* error) {
        if (std::string why; !o.masks.IsValid(&why)) return FailValidation(error, "masks: " + why);
        if (o.input.empty()) {
          return FailValidation(error, "no input (a video, a folder of images or a dataset)");
        }
        // PlantStageIndex throws UserError naming the flag for an unknown stage.
        if (!o.from_stage.empty()) PlantStageIndex(o.from_stage, "--from");
        if (!o.to_stage.empty()) PlantStageIndex(o.to_stage, "--to");
        if (!o.from_stage.empty() && !o.to_stage.empty() &&
            PlantStageIndex(o.from_stage, "--from") > PlantStageIndex(o.to_stage, "--to")) {
          return FailValidation(error,
                                fmt::format("--from {} comes after --to {}", o.from_stage, o.to_stage));
        }
        return true;
      });
}

fs::path Resolve(const fs::path& base_dir, const fs::path& p) {
  return p.empty() || p.is_absolute() || base_dir.empty() ? p : base_dir / p;
}

}  // namespace

const OptionTable<RunOptions>& RunOptions::Table() {
  static const OptionTable<RunOptions> table = MakeTable();
  return table;
}

bool RunOptions::IsValid(std::string* error) const { return Table().IsValid(*this, error); }

Json RunOptions::ToJson() const {
  Json j = Table().ToJson(*this);
  if (!training.empty()) j["training"] = training;  // absent: the record of older runs
  j["masks"] = masks.ToJson();
  return j;
}

void RunOptions::UpdateFromJson(const Json& j, const std::string& context, const fs::path& base_dir) {
  if (!j.is_object()) throw UserError(context, "not a JSON object", DescribeJson(j), "an object of run options");
  Json fields = j;
  if (fields.contains("time_budget")) {
    const Json t = fields["time_budget"];
    fields.erase("time_budget");
    if (t.is_number()) {
      fields["time_budget_s"] = t;
    } else if (t.is_string()) {
      fields["time_budget_s"] = ParseDuration(t.get<std::string>(), context + ": time_budget");
    } else {
      throw UserError(context, "key \"time_budget\" has the wrong type", DescribeJson(t), "seconds or \"3m\"");
    }
  }
  if (fields.contains("background") && fields["background"].is_string()) {
    fields["background"] = ParseBackground(fields["background"].get<std::string>(), context + ": background");
  }
  Json overrides;
  if (fields.contains("training")) {
    overrides = fields["training"];
    fields.erase("training");
    train::TrainOptions scratch;  // checks every key and value now, naming the manifest
    scratch.UpdateFromJson(overrides, context + ": training");
  }
  Json mask_fields;
  if (fields.contains("masks")) {
    mask_fields = fields["masks"];
    fields.erase("masks");
  }
  Table().UpdateFromJson(this, fields, context, "option");
  if (!mask_fields.is_null()) {
    masks.UpdateFromJson(mask_fields, context + ": masks");
    if (!masks.masks_dir.empty()) masks.masks_dir = Resolve(base_dir, masks.masks_dir);
  }
  // Paths in a manifest are relative to the manifest's folder.
  if (fields.contains("poses_from")) poses_from = Resolve(base_dir, poses_from);
  if (fields.contains("calibration")) calibration = Resolve(base_dir, calibration);
  if (fields.contains("input")) input = Resolve(base_dir, input);
  if (overrides.is_object()) {
    for (const auto& [key, value] : overrides.items()) training[key] = value;
  }
}

}  // namespace plantnerf::pipeline
