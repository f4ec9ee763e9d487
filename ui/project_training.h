// How a project was trained before, so that the viewer's in-process run trains the same data the
// same way as `plantnerf train` / `plantnerf run` did. Above all the background colour: a plant
// filmed on white and trained on the preset's black background needs density everywhere to paint
// the white, the occupancy grid never prunes the empty space, every ray marches every sample (the
// run is many times slower) and a model resumed that way unlearns its scene. Also the data options
// (downscale, held-out split, frame cap, dataset) the uncertainty maps and the calibration are tied
// to, and the overrides the user gave (learning rate, batch, seed, loss, early stop).
#pragma once

#include <filesystem>
#include <string>

#include "core/pipeline/train_stage.h"
#include "ui/live_training.h"

namespace plantnerf::ui {

// The train-stage options recorded for `project`, from the first source that has them:
//   1. <project>/project.json, the train stage's "options" (what `plantnerf run` ran with);
//   2. <project>/model/config.json, the resolved config of the last run (`plantnerf train` or the
//      viewer): its preset, background and "data" section (downscale, holdout_every, max_frames,
//      the dataset when it is not the project's own poses/);
//   3. none: TrainStageOptions' defaults.
// `source` (may be null) gets the file used ("" for none). Iterations, time budget and resume are
// never taken (the run sets its own). Throws UserError naming the file when it exists but is not
// what it should be.
pipeline::TrainStageOptions RecordedTrainStageOptions(const std::filesystem::path& project,
                                                      std::string* source = nullptr);

// The options of the viewer's in-process run of `project`: the recorded ones with `live`'s
// preset, iterations, budget and whichever of its data options and background it sets. A preset
// other than the recorded one drops the recorded learning rate and batch size (they belong to
// that preset). `source` as for RecordedTrainStageOptions.
pipeline::TrainStageOptions LiveStageOptions(const std::filesystem::path& project,
                                             const LiveTrainingOptions& live,
                                             std::string* source = nullptr);

// The `plantnerf train` flags that give a run `o`'s background and data options, e.g.
// " --background 1,1,1 --downscale 2" ("" when they are the defaults): what the Train button of
// the stages panel appends, so the CLI run trains the project as it was trained.
std::string TrainDataFlags(const pipeline::TrainStageOptions& o);

}  // namespace plantnerf::ui
