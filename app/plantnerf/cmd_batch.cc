// `plantnerf batch <manifest.json> [-o <batch>] [--force]`: many plants (core/pipeline/batch.h).
// Plants run one after another with every core each; the calibration plants' held-out residuals
// build <batch>/calibration/, which the test plants then use. Resumable like `plantnerf run`;
// <batch>/batch.json records what ran and <batch>/status/<plant>.json how each plant stands.
// The manifest schema is in docs/formats.md; running on a cluster is in docs/cluster.md.
//
//   --phase P --plant NAME --shard I/N   one part for some plants (a scheduler's job, a shell loop)
//   --status                             the per-plant table (done, running, failed, pending)
//   --slurm [--dry-run | --submit]       the batch as Slurm jobs (core/pipeline/slurm.h)
//
// Exit codes: 0 all selected plants done; 1 a plant failed (the others ran; the list is printed
// and kept in the status files and batch.json) or bad input; 130 a stage was interrupted.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <fmt/format.h>

#include "app/plantnerf/command.h"
#include "core/pipeline/batch.h"
#include "core/pipeline/batch_status.h"
#include "core/pipeline/interrupt.h"
#include "core/pipeline/slurm.h"
#include "core/util/check.h"

namespace plantnerf::cli {
namespace {

struct BatchArgs {
  std::string manifest;
  std::string output;
  std::string phase = "all";
  std::vector<std::string> plants;
  std::string shard;
  bool status = false;
  bool slurm = false;
  bool submit = false;
  bool dry_run = false;
  std::string slurm_config;
  std::string partition, time, mem;
  int cpus_per_task = 0;
  std::vector<std::string> sbatch_lines;
  pipeline::BatchRunOptions run;
};

std::filesystem::path BatchDir(const BatchArgs& args, const pipeline::BatchManifest& manifest) {
  namespace fs = std::filesystem;
  return args.output.empty() ? fs::absolute(manifest.path).parent_path().lexically_normal()
                             : fs::absolute(args.output).lexically_normal();
}

int RunStatus(const BatchArgs& args, const pipeline::BatchManifest& manifest, const GlobalFlags& flags) {
  const auto dir = BatchDir(args, manifest);
  const auto plants = pipeline::ReadBatchStatus(manifest, dir);
  PrintSummary(flags, pipeline::BatchStatusJson(plants), pipeline::BatchStatusTable(plants, dir));
  return kExitOk;
}

int RunSlurm(const BatchArgs& args, const pipeline::BatchManifest& manifest, const GlobalFlags& flags) {
  pipeline::SlurmOptions options;
  if (!args.slurm_config.empty()) options.UpdateFromFile(args.slurm_config);
  for (auto* r : {&options.plants, &options.test}) {
    if (!args.partition.empty()) r->partition = args.partition;
    if (!args.time.empty()) r->time = args.time;
    if (!args.mem.empty()) r->mem = args.mem;
    if (args.cpus_per_task > 0) r->cpus_per_task = args.cpus_per_task;
  }
  for (auto* r : {&options.plants, &options.calibrate, &options.test, &options.eval}) {
    if (!args.partition.empty()) r->partition = args.partition;
    for (const auto& line : args.sbatch_lines) r->sbatch.push_back(line);
  }
  if (args.run.checkpoint_minutes >= 0) {
    options.batch_args.push_back("--checkpoint-minutes");
    options.batch_args.push_back(fmt::format("{:g}", args.run.checkpoint_minutes));
  }
  const auto dir = BatchDir(args, manifest);
  const auto scripts = pipeline::MakeSlurmScripts(manifest, dir, options);
  if (args.dry_run) {
    for (const auto& s : scripts) std::cout << "#### " << (dir / "slurm" / s.name).string() << "\n" << s.text << "\n";
    return kExitOk;
  }
  const auto folder = pipeline::WriteSlurmScripts(scripts, dir);
  if (!args.submit) {
    PrintSummary(flags, {{"slurm", folder.string()}},
                 "Slurm scripts in " + folder.string() + "; submit with: bash " + (folder / "submit.sh").string());
    return kExitOk;
  }
  const std::string command = "bash '" + (folder / "submit.sh").string() + "' 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) throw UserError("sbatch", "could not start the submit script", command, "bash and sbatch on the PATH");
  std::string output;
  char buffer[512];
  while (fgets(buffer, sizeof(buffer), pipe) != nullptr) output += buffer;
  const int status = pclose(pipe);
  if (status != 0) {
    throw UserError((folder / "submit.sh").string(), "submission failed", output,
                    "sbatch reachable (a Slurm cluster; SLURM_CONF set where needed)");
  }
  Json jobs = ReadJsonFile(folder / "jobs.json");
  PrintSummary(flags, {{"slurm", folder.string()}, {"jobs", jobs}},
               "submitted: " + output + "status: plantnerf batch " + manifest.path.string() +
                   (args.output.empty() ? "" : " -o " + dir.string()) + " --status");
  return kExitOk;
}

int RunBatchCommand(BatchArgs args, const GlobalFlags& flags) {
  // -o names itself first: a file given as the batch folder is the problem even when the
  // manifest has problems too.
  std::error_code ec;
  if (!args.output.empty() && std::filesystem::exists(args.output, ec) &&
      !std::filesystem::is_directory(args.output, ec)) {
    throw UserError(args.output, "cannot use it as the batch folder: it is not a folder", "",
                    "a folder or a new path");
  }
  const pipeline::BatchManifest manifest = pipeline::ReadBatchManifest(args.manifest);
  if (args.status) return RunStatus(args, manifest, flags);
  if (args.slurm || args.submit || args.dry_run) return RunSlurm(args, manifest, flags);
  args.run.phase = pipeline::ParseBatchPhase(args.phase, "--phase");
  args.run.plants = args.plants;
  if (!args.shard.empty()) pipeline::ParseShard(args.shard, "--shard", &args.run.shard_index, &args.run.shard_count);
  args.run.print = !flags.json && !flags.quiet;
  const pipeline::InterruptibleRun interruptible(flags.threads, !flags.json && !flags.quiet);
  const auto dir = BatchDir(args, manifest);
  const pipeline::BatchSummary summary = pipeline::RunBatch(manifest, dir, args.run, interruptible.context());
  std::string text = "== time per plant and stage\n" + summary.TimeTable() + "\nbatch: " + summary.batch_dir.string();
  bool failed = !summary.failures.empty();
  if (args.run.phase == pipeline::BatchPhase::kSummary || args.run.phase == pipeline::BatchPhase::kAll) {
    const auto plants = pipeline::ReadBatchStatus(manifest, dir);
    text += "\n== status\n" + pipeline::BatchStatusTable(plants, dir);
    for (const auto& p : plants) failed = failed || p.state == "failed";
  }
  if (summary.interrupted) text += "\ninterrupted: run the same command again to continue";
  PrintSummary(flags, summary.ToJson(), text);
  if (summary.interrupted) return interruptible.ExitCode();
  return failed ? kExitUserError : kExitOk;
}

CommandRunner SetupBatch(CLI::App* app, const GlobalFlags& flags) {
  auto args = std::make_shared<BatchArgs>();
  app->add_option("manifest", args->manifest,
                  "Batch manifest (JSON: name, defaults, plants with name, input, role)")
      ->required();
  app->add_option("-o,--output", args->output,
                  "Batch folder (default: the manifest's folder; the manifest is copied in)");
  app->add_flag("--force", args->run.force, "Rerun every stage of every selected plant");
  app->add_option("--phase", args->phase,
                  "Part to run: all, plants (every plant; test plants up to their maps), calibrate, "
                  "test (test plants with the store), summary")
      ->capture_default_str();
  app->add_option("--plant", args->plants, "Only this plant (repeatable)");
  app->add_option("--shard", args->shard, "Only the plants whose manifest index i has i % N == I (I/N, 0-based)");
  app->add_flag("--keep-going,!--fail-fast", args->run.keep_going,
                "Default --keep-going: a failed plant is recorded and the others go on; "
                "--fail-fast stops at the first failure");
  app->add_option("--checkpoint-minutes", args->run.checkpoint_minutes,
                  "Also write a training checkpoint every this many minutes (default: the manifest's, 0)");
  app->add_flag("--status", args->status, "Print the per-plant status table and exit");
  app->add_flag("--slurm", args->slurm, "Write the batch as Slurm jobs into <batch>/slurm/");
  app->add_flag("--submit", args->submit, "With --slurm: also submit them (sbatch)");
  app->add_flag("--dry-run", args->dry_run, "With --slurm: print the scripts, write nothing");
  app->add_option("--slurm-config", args->slurm_config,
                  "Slurm config JSON (partition, time, mem, cpus_per_task, sbatch, jobs, ...)");
  app->add_option("--partition", args->partition, "Slurm partition of every job");
  app->add_option("--time", args->time, "Slurm time limit of each plant task (e.g. 04:00:00)");
  app->add_option("--mem", args->mem, "Slurm memory of each plant task (e.g. 8G)");
  app->add_option("--cpus-per-task", args->cpus_per_task, "Slurm CPUs of each plant task");
  app->add_option("--sbatch-line", args->sbatch_lines, "Extra #SBATCH line for every job (repeatable)");
  return [args, &flags]() { return RunBatchCommand(*args, flags); };
}

}  // namespace

PLANTNERF_REGISTER_COMMAND(batch, "batch",
                           "Many plants from a manifest: train / calibration / test roles, "
                           "calibration applied to the test plants (resumable; --slurm for a cluster)",
                           SetupBatch);

}  // namespace plantnerf::cli
