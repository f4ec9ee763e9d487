#include "core/train/project.h"

#include <cmath>

#include <fmt/format.h>

#include "core/util/check.h"

namespace plantnerf::train {
namespace fs = std::filesystem;

ProjectPaths ResolveProject(const fs::path& input, const fs::path& output) {
  if (!fs::exists(input)) {
    throw UserError(input.string(), "no such project or dataset", "",
                    "a project folder with poses/transforms.json, or a dataset");
  }
  ProjectPaths p;
  if (fs::is_directory(input) && fs::exists(input / "poses")) {
    p.project = input;
    p.dataset = fs::exists(input / "poses" / "transforms.json") ? input / "poses" / "transforms.json"
                                                                : input / "poses";
  } else {
    p.dataset = input;
    p.project = fs::is_directory(input) ? input : input.parent_path();
  }
  if (DetectDatasetFormat(p.dataset).empty()) {
    throw UserError(p.dataset.string(), "not a dataset LoadDataset recognises", "",
                    "transforms.json, a COLMAP model or a ROMI scan folder");
  }
  if (!output.empty()) p.project = output;
  if (p.project.empty()) p.project = ".";
  p.model_dir = p.project / "model";
  p.checkpoint = p.model_dir / "checkpoint.bin";
  p.config = p.model_dir / "config.json";
  p.log = p.model_dir / "train_log.csv";
  p.summary = p.model_dir / "train_summary.json";
  p.maps_dir = p.project / "maps";
  return p;
}

double ParseDuration(const std::string& text, const std::string& option) {
  double factor = 1.0;
  std::string number = text;
  if (!number.empty()) {
    const char unit = number.back();
    if (unit == 's' || unit == 'm' || unit == 'h') {
      factor = unit == 's' ? 1.0 : unit == 'm' ? 60.0 : 3600.0;
      number.pop_back();
    }
  }
  size_t used = 0;
  double value = -1;
  try {
    value = std::stod(number, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (number.empty() || used != number.size() || !std::isfinite(value) || value < 0) {
    throw UserError(option, "not a duration", text, "seconds, or a number with s, m or h (10m)");
  }
  return value * factor;
}

}  // namespace plantnerf::train
