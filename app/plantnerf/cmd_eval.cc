// `plantnerf eval <benchmark> -o results/ [--folds 5] [--alpha 0.05,0.1,0.15,0.2] [--real P …]`:
// the evaluation protocol of a synth benchmark (core/eval/protocol.h): plant-wise K-fold
// calibration of every interval method within each configuration, bootstrap intervals over
// plants, Wilcoxon tests (paired by base plant across configurations), PSNR / SSIM groupings, the
// per-region table, and real projects (within-scene split and synth → real calibration). Writes
// results/tables.md, results/results.json and results/report.html.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "app/plantnerf/command.h"
#include "core/eval/protocol.h"
#include "core/eval/protocol_report.h"
#include "core/eval/protocol_tables.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "core/util/json.h"
#include "core/util/logging.h"

namespace plantnerf {
namespace {

cli::CommandRunner SetupEval(CLI::App* app, const cli::GlobalFlags& flags) {
  struct Args {
    std::string benchmark;
    std::string output;
    int folds = 5;
    std::string alphas = "0.05,0.1,0.15,0.2";
    uint64_t seed = 20261214;
    int resamples = 10000;
    bool no_ssim = false;
    std::vector<std::string> real;
  };
  auto args = std::make_shared<Args>();
  app->add_option("benchmark", args->benchmark,
                  "Benchmark folder: manifest.json + one plant project per plant (plantnerf batch)")
      ->required();
  app->add_option("-o,--output", args->output, "Results folder (tables.md, results.json, report.html)")
      ->required();
  app->add_option("--folds", args->folds, "K of the plant-wise K-fold")->capture_default_str()
      ->check(cli::IntegerIn(2, 100));
  app->add_option("--alpha", args->alphas, "Miscoverage levels, comma-separated")
      ->capture_default_str();
  app->add_option("--seed", args->seed, "Fold assignment seed")->capture_default_str();
  app->add_option("--resamples", args->resamples, "Bootstrap resamples")->capture_default_str()
      ->check(cli::IntegerIn(1, 1000000));
  app->add_flag("--no-ssim", args->no_ssim, "Skip the SSIM of the held-out maps (faster)");
  app->add_option("--real", args->real,
                  "A real project (after plantnerf uncertainty) to evaluate beside the benchmark; "
                  "repeat for several");

  return [args, &flags]() {
    eval::ProtocolOptions options;
    options.folds = args->folds;
    options.alphas = eval::ParseAlphaList(args->alphas);
    options.seed = args->seed;
    options.bootstrap.resamples = args->resamples;
    options.compute_ssim = !args->no_ssim;
    std::string error;
    if (!options.IsValid(&error)) throw UserError("eval", error);
    eval::Benchmark bench = eval::LoadBenchmark(args->benchmark);
    std::string real_flags;
    for (const std::string& p : args->real) {
      eval::AddRealProject(&bench, p);
      real_flags += " --real " + p;
    }
    const eval::ProtocolResult result = eval::RunProtocol(
        bench, options, [&](const std::string& line) { LogInfo("{}", line); });
    const std::string command =
        fmt::format("plantnerf eval {} -o {} --folds {} --alpha {} --seed {} --resamples {}{}{}",
                    args->benchmark, args->output, args->folds, args->alphas, args->seed,
                    args->resamples, args->no_ssim ? " --no-ssim" : "", real_flags);
    const auto tables = eval::ProtocolTables(result);
    const std::string markdown = eval::TablesMarkdown(result, tables, command);
    const std::string html = eval::BenchmarkReportHtml(result, tables, command);
    Json json = result.ToJson();
    json["command"] = command;
    const std::filesystem::path out(args->output);
    WriteFileAtomic(out / "tables.md", markdown);
    WriteJsonFile(out / "results.json", json);
    WriteFileAtomic(out / "report.html", html);
    int tested = 0;
    for (const auto& p : result.plants) tested += p.methods.empty() ? 0 : 1;
    const std::string text = fmt::format(
        "eval: {} plants ({} with residuals, {} folds), {:.1f} s → {}/tables.md, results.json, "
        "report.html\n",
        result.plants.size(), tested, result.folds_used, result.seconds, out.string());
    cli::PrintSummary(flags,
                      {{"plants", result.plants.size()},
                       {"tested_plants", tested},
                       {"folds", result.folds_used},
                       {"seconds", result.seconds},
                       {"tables", (out / "tables.md").string()},
                       {"results", (out / "results.json").string()},
                       {"report", (out / "report.html").string()}},
                      text + markdown);
    return static_cast<int>(kExitOk);
  };
}

}  // namespace
}  // namespace plantnerf

PLANTNERF_REGISTER_COMMAND(eval, "eval",
                           "Evaluate a benchmark: plant-wise K-fold calibration, tables, report.html",
                           plantnerf::SetupEval);
