#include "core/pipeline/stage.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/train/trainer.h"

namespace plantnerf::pipeline {

void StopToken::RequestStop() {
  requested_.store(true);
  if (train::Trainer* trainer = trainer_.load()) trainer->RequestStop();
}

std::string StageStatusName(StageStatus status) {
  switch (status) {
    case StageStatus::kDone: return "done";
    case StageStatus::kInterrupted: return "interrupted";
    case StageStatus::kFailed: return "failed";
  }
  return "failed";
}

const std::vector<std::string>& PlantStageNames() {
  static const std::vector<std::string> names = {"select", "pose",        "masks", "train",
                                                 "uncertainty", "calibration", "mesh", "guide",
                                                 "report"};
  return names;
}

int PlantStageIndex(const std::string& name, const std::string& option) {
  const auto& names = PlantStageNames();
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  throw UserError(option, "unknown stage", "\"" + name + "\"", fmt::format("one of {}", fmt::join(names, ", ")));
}

}  // namespace plantnerf::pipeline
