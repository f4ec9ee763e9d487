// A batch as Slurm jobs (`plantnerf batch --slurm`), laid out like submitit / snakemake's Slurm
// executor: one sbatch script per step in <batch>/slurm/, chained by a submit script.
//
//   1_plants.sbatch     job array, one task per plant: `batch --phase plants --plant NAME`
//                       (train and calibration plants: every stage; test plants: up to their maps)
//   2_calibrate.sbatch  after every plants task ended (afterany): the store from the calibration
//                       plants that finished (`--phase calibrate`)
//   3_test.sbatch       job array over the test plants, after the calibration (afterany):
//                       calibration → mesh → guide → report (`--phase test`)
//   4_eval.sbatch       after every test task ended (afterany): `--phase summary` (status table,
//                       failures into batch.json), then `plantnerf eval` of the batch folder
//   submit.sh           sbatch --parsable of the four with their dependencies; prints and writes
//                       the job ids to slurm/jobs.json
//
// Dependencies are afterany, never afterok: a failed plant is recorded in its status file and the
// next step goes on without it (an afterok dependent of a failed job stays pending for ever
// unless the cluster sets DependencyParameters=kill_invalid_depend). Each task may be requeued
// (--requeue; preemption or `scontrol requeue`): the rerun skips the stages that are done and the
// trainer continues from its last checkpoint.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/util/json.h"

namespace plantnerf::pipeline {

struct BatchManifest;

// Resources of one job (or of every task of an array).
struct SlurmJobResources {
  std::string partition;            // --partition; empty (default): the cluster's default
  std::string time = "04:00:00";    // --time limit ([D-]HH:MM:SS or minutes)
  std::string mem = "8G";           // --mem per node (e.g. 8G, 16000M)
  int cpus_per_task = 4;            // --cpus-per-task (the threads plantnerf uses), ≥ 1
  std::vector<std::string> sbatch;  // extra lines, each written as "#SBATCH <line>" (e.g.
                                    // "--gres=gpu:1", "--account=lab")

  // Non-empty time and mem, cpus ≥ 1, no newline in any value; writes the problem to `error`.
  bool IsValid(std::string* error) const;
  // {"partition", "time", "mem", "cpus_per_task", "sbatch"}.
  Json ToJson() const;
  // Sets the keys present in `j` (those of ToJson); throws UserError naming `context` and the key
  // for an unknown key or a value of the wrong type.
  void UpdateFromJson(const Json& j, const std::string& context);
};

// Everything the generated scripts need besides the manifest.
struct SlurmOptions {
  SlurmJobResources plants;     // the plants array (training dominates)
  SlurmJobResources calibrate;  // the calibration job (default 1 CPU, 2G, 30 min)
  SlurmJobResources test;       // the test-plants array
  SlurmJobResources eval;       // the summary + eval job (default 1 CPU, 4G, 1 h)
  int max_parallel = 0;         // > 0: at most this many array tasks at once ("%N"); 0: no limit
  std::string job_name;         // job name prefix; empty (default): the batch name
  std::string plantnerf;        // the plantnerf binary the jobs run; empty: this one
  std::vector<std::string> setup;  // shell lines run before plantnerf (e.g. "module load gcc")
  std::vector<std::string> batch_args;  // extra arguments of every `plantnerf batch` call (e.g.
                                        // "--checkpoint-minutes 10")
  std::vector<std::string> eval_args = {"--folds", "2", "--no-ssim"};  // extra `plantnerf eval`
                                        // arguments; ["skip"]: no eval, the summary only

  SlurmOptions();
  // Every job's resources valid, max_parallel ≥ 0; writes the first problem to `error`.
  bool IsValid(std::string* error) const;
  // Reads a config file: {"partition", "time", "mem", "cpus_per_task", "sbatch" (for every job),
  // "jobs": {"plants"|"calibrate"|"test"|"eval": {the same keys}}, "max_parallel", "job_name",
  // "plantnerf", "setup", "batch_args", "eval_args"}. Throws UserError naming the file and the key.
  void UpdateFromFile(const std::filesystem::path& path);
  // Sets the keys of UpdateFromFile from `j`; `context` names the source in errors.
  void UpdateFromJson(const Json& j, const std::string& context);
};

// One generated file.
struct SlurmScript {
  std::string name;  // file name in <batch>/slurm/ (e.g. "1_plants.sbatch")
  std::string text;  // its content
};

// The scripts of the batch (see the top): `manifest` run into `batch_dir` (both absolute in the
// scripts). Test-plant and calibration jobs are left out when the manifest has none. Throws
// UserError for invalid options.
std::vector<SlurmScript> MakeSlurmScripts(const BatchManifest& manifest,
                                          const std::filesystem::path& batch_dir,
                                          const SlurmOptions& options);

// Writes `scripts` into <batch_dir>/slurm/ (atomically; .sh and .sbatch executable) and returns
// the folder.
std::filesystem::path WriteSlurmScripts(const std::vector<SlurmScript>& scripts,
                                        const std::filesystem::path& batch_dir);

}  // namespace plantnerf::pipeline
