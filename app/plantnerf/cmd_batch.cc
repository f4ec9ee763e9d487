// `plantnerf batch <manifest.json> [-o <batch>] [--force]`: many plants (core/pipeline/batch.h).
// Plants run one after another with every core each; the calibration plants' held-out residuals
// build <batch>/calibration/, which the test plants then use. Resumable like `plantnerf run`;
// <batch>/batch.json records what ran. The manifest schema is in docs/formats.md.
#include <filesystem>

#include "app/plantnerf/command.h"
#include "core/pipeline/batch.h"
#include "core/pipeline/interrupt.h"

namespace plantnerf::cli {
namespace {

struct BatchArgs {
  std::string manifest;
  std::string output;
  bool force = false;
};

int RunBatchCommand(const BatchArgs& args, const GlobalFlags& flags) {
  namespace fs = std::filesystem;
  const pipeline::BatchManifest manifest = pipeline::ReadBatchManifest(args.manifest);
  const pipeline::InterruptibleRun interruptible(flags.threads, !flags.json && !flags.quiet);
  const pipeline::StageContext& context = interruptible.context();
  const fs::path out = args.output.empty() ? fs::path() : fs::absolute(args.output).lexically_normal();
  const pipeline::BatchSummary summary =
      pipeline::RunBatch(manifest, out, args.force, context, !flags.json && !flags.quiet);
  std::string text = "== time per plant and stage\n" + summary.TimeTable() +
                     "\nbatch: " + summary.batch_dir.string();
  if (summary.interrupted) text += "\ninterrupted: run the same command again to continue";
  PrintSummary(flags, summary.ToJson(), text);
  return summary.interrupted ? interruptible.ExitCode() : kExitOk;
}

CommandRunner SetupBatch(CLI::App* app, const GlobalFlags& flags) {
  auto args = std::make_shared<BatchArgs>();
  app->add_option("manifest", args->manifest,
                  "Batch manifest (JSON: name, defaults, plants with name, input, role)")
      ->required();
  app->add_option("-o,--output", args->output,
                  "Batch folder (default: the manifest's folder; the manifest is copied in)");
  app->add_flag("--force", args->force, "Rerun every stage of every plant");
  return [args, &flags]() { return RunBatchCommand(*args, flags); };
}

}  // namespace

PLANTNERF_REGISTER_COMMAND(batch, "batch",
                           "Many plants from a manifest: train / calibration / test roles, "
                           "calibration applied to the test plants (resumable)",
                           SetupBatch);

}  // namespace plantnerf::cli
