// Records and manifests of the pipeline, written by plantnerf or by hand: a project's
// project.json and batch manifests.
#include "core/pipeline/batch.h"
#include "core/pipeline/record_file.h"
#include "core/pipeline/runner.h"
#include "core/pipeline/stage_runner.h"
#include "core/pipeline/train_stage.h"
#include "tests/fuzz/fuzz_targets.h"

namespace plantnerf::fuzz {
namespace fs = std::filesystem;

// project.json as `plantnerf run` reads it before it runs anything: the record, each plant
// stage's skip/resume decision (options hash, input fingerprints, status, progress), and the
// train stage's recorded options (what the viewer trains a project with). Then one RunStages call
// with stages that do nothing, so the resume path reads the record's progress too.
int FuzzProjectJson(const uint8_t* data, size_t size) {
  QuietLogs();
  const fs::path& project = ScratchDir("project");
  const fs::path path = pipeline::ProjectRecordPath(project);
  WriteBytes(path, {reinterpret_cast<const char*>(data), size});
  WriteBytes(project / "input.txt", "an input file the stages fingerprint\n");
  RunReader([&] {
    pipeline::RecordFile record(path);
    std::vector<pipeline::StageSpec> specs;
    for (const std::string& name : pipeline::PlantStageNames()) {
      pipeline::StageSpec spec;
      spec.name = name;
      spec.options = {{"stage", name}};
      spec.inputs = {project / "input.txt"};
      spec.outputs = {project / "input.txt"};
      spec.run = [](const pipeline::StageContext& context) {
        pipeline::StageOutcome outcome;
        outcome.summary = {{"resumed", context.resume}, {"progress", context.previous_progress}};
        return outcome;
      };
      (void)pipeline::WhyStageMustRun(spec, record.Stage(name), record.paths());
      specs.push_back(std::move(spec));
    }
    if (const Json* train = record.Stage("train"); train && train->contains("options")) {
      (void)pipeline::TrainStageOptions::FromJson(train->at("options"),
                                                  path.string() + ": stages.train.options");
    }
    pipeline::StageRunOptions options;
    options.print = false;
    (void)pipeline::RunStages(&record, specs, options, pipeline::StageContext());
  });
  return 0;
}

// A batch manifest as `plantnerf batch` reads it before it runs: the manifest, every plant's
// options, and the stages each plant would run. Plant inputs are files of the input's other
// sections (e.g. "=== plant-a/transforms.json").
int FuzzBatchManifest(const uint8_t* data, size_t size) {
  QuietLogs();
  const fs::path& dir = ScratchDir("batch");
  WriteSections(dir, SplitSections({reinterpret_cast<const char*>(data), size}, "manifest.json"));
  RunReader([&] {
    const pipeline::BatchManifest manifest = pipeline::ReadBatchManifest(dir / "manifest.json");
    for (const pipeline::BatchPlant& plant : manifest.plants) {
      (void)pipeline::BuildPlantStages(dir / "out" / plant.name, plant.options);
    }
  });
  return 0;
}

}  // namespace plantnerf::fuzz
