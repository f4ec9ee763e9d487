// One plant end to end: select → pose → masks → train → uncertainty →
// calibration → mesh → guide → report, into a project folder, resumable through
// <project>/project.json (stage_runner.h has the resume rule). `plantnerf run` is a thin wrapper.
//
// Inputs: a video file or an image folder (all stages; poses by COLMAP, or imported from
// `poses_from`), or a dataset with poses (transforms.json, COLMAP model, ROMI scan; select and
// pose are not needed and do not run).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/masks/mask_options.h"
#include "core/pipeline/stage.h"
#include "core/pipeline/stage_runner.h"
#include "core/util/json.h"
#include "core/util/options.h"

namespace plantnerf::pipeline {

// What the run's input is.
enum class InputKind { kVideo, kImageFolder, kDataset };
// "video", "image folder", "dataset".
std::string InputKindName(InputKind kind);
// Classifies `input`: a dataset LoadDataset recognises, else a video file (by extension: mp4,
// avi, mov, mkv, m4v, webm), else a folder holding images. Throws UserError naming the path
// otherwise.
InputKind DetectInputKind(const std::filesystem::path& input);

// Options of one plant run (the flags of `plantnerf run`; a batch manifest's "defaults" and plant
// overrides use the same names, see UpdateFromJson).
struct RunOptions {
  std::filesystem::path input;       // video, image folder or dataset (required)
  std::string preset = "fast";       // field preset (fast, balanced, paper or a .json path)
  int num_frames = 30;               // frames to select, N ≥ 3 ("n")
  std::string strategy = "visar";    // frame selection: "visar" (scores + NMS) or "uniform" (evenly spaced)
  double time_budget_s = 0.0;        // training wall-clock budget; 0: the preset's iterations only
  int64_t iterations = 0;            // > 0: training iterations instead of the preset's ("iters")
  std::filesystem::path poses_from;  // import known poses from this dataset instead of COLMAP
  std::filesystem::path calibration; // calibration store to apply; empty: none
  double alpha = 0.1;                // miscoverage level of the mesh filter, in (0, 1)
  std::vector<double> background;    // training background r, g, b; empty: the preset's
  int downscale = 0;                 // image downscale factor for training (≥ 1); 0: automatic
  int holdout_every = 8;             // hold out frame i when i % N == 0 (≥ 1: calibration needs held-out views)
  int uncertainty_passes = 20;       // MC-Dropout passes K of the maps ("K", ≥ 2)
  int mesh_resolution = 0;           // marching-cubes grid points along the longest side; 0: automatic
  int guide_passes = 8;              // MC-Dropout passes per guidance view (≥ 2)
  int guide_size = 32;               // guidance virtual view size in pixels
  std::string from_stage;            // rerun this stage and all later ones; empty: only what changed
  std::string to_stage;              // stop after this stage; empty: run to the report
  bool force = false;                // rerun every stage
  double checkpoint_minutes = 0.0;   // > 0: a training checkpoint every this many minutes too
                                     // ("checkpoint_minutes"; does not change results)
  Json training = Json::object();    // further training overrides by TrainOptions key ("training")
  masks::MaskOptions masks;          // plant masks of the frames ("masks": MaskOptions keys)

  // The fields (JSON key, member, rule, help, CLI flag) except `training`: IsValid, ToJson,
  // UpdateFromJson and the flags of `plantnerf run` all come from this table (run_options.cc).
  static const OptionTable<RunOptions>& Table();
  // Ranges of every option; writes the first problem to `error`.
  bool IsValid(std::string* error) const;
  // Every option as JSON (stored in project.json): the table's keys, plus "training" when set.
  Json ToJson() const;
  // Sets the options named in `j`: the table's keys, "training" (TrainOptions keys, merged), "masks"
  // (MaskOptions keys), and
  // "time_budget" (seconds or "3m") for time_budget_s. Relative paths are taken relative to
  // `base_dir`. Throws UserError naming `context` and the key for an unknown key or a value of
  // the wrong type.
  void UpdateFromJson(const Json& j, const std::string& context,
                      const std::filesystem::path& base_dir);
};

// The stages of a run of `options` on `project`, in order (select and pose only for a video or
// image-folder input; truncated after options.to_stage). Throws UserError for invalid options, a
// bad input, --poses-from with a dataset input, or an unknown --to stage.
std::vector<StageSpec> BuildPlantStages(const std::filesystem::path& project, const RunOptions& options);

// What a plant run did.
struct PlantRunSummary {
  std::filesystem::path project;  // the project folder
  InputKind input_kind = InputKind::kVideo;
  StagesSummary stages;           // per stage status and time
  // {"project", "input_kind", "stages": [...], "interrupted", "wall_s"}.
  Json ToJson() const;
};

// <project>/project.json.
std::filesystem::path ProjectRecordPath(const std::filesystem::path& project);

// Runs the plant (creates `project`; writes the options and input into project.json next to the
// stage records). With `print`, one line per stage on stderr. Stops after an interrupted stage
// (summary.stages.interrupted); rethrows a failed stage's error after recording it. Paths inside
// `path_root` (empty: the project folder; a batch passes its batch folder) are recorded relative
// to the project, so the folder can be moved or copied and still resumes (record_file.h).
PlantRunSummary RunPlant(const std::filesystem::path& project, const RunOptions& options,
                         const StageContext& context, bool print = true,
                         const std::string& label = "",
                         const std::filesystem::path& path_root = {});

}  // namespace plantnerf::pipeline
