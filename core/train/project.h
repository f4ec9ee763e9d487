// Where training reads from and writes to in a plant project folder (DESIGN.md §1):
//   <project>/poses/transforms.json   the posed frames (or a dataset path given directly)
//   <project>/model/checkpoint.bin    the checkpoint (config inside)
//   <project>/model/config.json       the resolved config, human-readable
//   <project>/model/train_log.csv     one row per log interval
//   <project>/model/train_summary.json the TrainSummary of the last run
//   <project>/maps/                   renders (plantnerf render)
// Also the small parsers the CLI shares with the pipeline. Loading the trained model is
// core/model/model_loading.h.
#pragma once

#include <filesystem>
#include <string>

#include "core/io/dataset.h"
#include "core/util/json.h"

namespace plantnerf::train {

// Paths of one training project.
struct ProjectPaths {
  std::filesystem::path project;     // the project folder (outputs go below it)
  std::filesystem::path dataset;     // what LoadDataset reads
  std::filesystem::path model_dir;   // project/model
  std::filesystem::path checkpoint;  // project/model/checkpoint.bin
  std::filesystem::path config;      // project/model/config.json
  std::filesystem::path log;         // project/model/train_log.csv
  std::filesystem::path summary;     // project/model/train_summary.json
  std::filesystem::path maps_dir;    // project/maps
};

// Resolves `input`: a project folder with poses/transforms.json (or poses/ holding a COLMAP model),
// else a dataset path (folder or file) that LoadDataset reads. Outputs go to `output` when not
// empty, else to the project folder (the input folder; a file's parent). Throws UserError when
// `input` does not exist or holds nothing LoadDataset recognises.
ProjectPaths ResolveProject(const std::filesystem::path& input, const std::filesystem::path& output);

// Parses a duration: "90" or "90s" (seconds), "10m", "1.5h". Throws UserError naming `option`
// for anything else or a negative value.
double ParseDuration(const std::string& text, const std::string& option);

}  // namespace plantnerf::train
