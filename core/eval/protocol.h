// The evaluation protocol of a synth benchmark (paper §4.1, §4.3; issue 9): plant-wise K-fold
// calibration. A benchmark is a batch folder — `<bench>/manifest.json` with
// {"name", "defaults": {…}, "plants": [{"name", "role", …}]} and `<bench>/<name>/` a plant
// project — or, without a manifest, every subfolder that is a plant project.
//
// Per plant the protocol reads maps/residuals.bin (core/conformal/residual_file.h),
// model/train_summary.json (held-out PSNR, time, iterations) and, when the maps and the
// held-out images are there, the SSIM of the rendered mean colour against the image.
//
// Plants with residuals are assigned to K folds (a seeded random partition, fold sizes differ by
// at most one). For fold k the plants of fold k are the test plants and all other plants calibrate
// (core/conformal EvaluateMethods with every standard method: conformal, plant-level CRC,
// uncalibrated MC-Dropout, aleatoric-only, epistemic-only). Each plant is a test plant exactly
// once, so every plant gets one value of each metric (coverage and width at each α, ECE, AUSE,
// NLL); the plant is the unit of the bootstrap 95 % intervals and of the Wilcoxon signed-rank
// tests between methods. Groupings by manifest fields ("n_frames", "preset", "selection", …)
// give the PSNR/SSIM-vs-N and VISAR-vs-uniform rows when the benchmark has such plants.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/conformal/metrics.h"
#include "core/conformal/scores.h"
#include "core/eval/statistics.h"
#include "core/util/json.h"

namespace plantnerf::eval {

// One plant of a benchmark.
struct BenchmarkPlant {
  std::string name;           // manifest name (= folder name)
  std::filesystem::path dir;  // the plant project folder
  std::string role;           // "train", "calibration", "test" or "" (no manifest)
  Json fields;                // manifest entry merged over the manifest's "defaults"
  bool has_residuals = false; // maps/residuals.bin exists
};

// A benchmark folder.
struct Benchmark {
  std::filesystem::path dir;           // the folder
  std::string name;                    // manifest "name", else the folder name
  bool has_manifest = false;           // manifest.json was read
  std::vector<BenchmarkPlant> plants;  // in manifest (or sorted folder) order
};

// True when `dir` looks like a plant project: it has model/, maps/ or project.json.
bool IsPlantProject(const std::filesystem::path& dir);

// Reads a benchmark. UserError naming the path when the folder is missing, the manifest is
// malformed (naming the key), a manifest plant's folder is missing, or there are no plants.
Benchmark LoadBenchmark(const std::filesystem::path& dir);

// Options of the protocol.
struct ProtocolOptions {
  int folds = 5;                                          // K of the plant-wise K-fold, ≥ 2
  std::vector<double> alphas = {0.05, 0.10, 0.15, 0.20};  // miscoverage levels, each in (0, 1)
  double epsilon = conformal::kDefaultEpsilon;            // ε of the scores, in (0, 1]
  uint64_t seed = 20261214;                               // fold assignment seed
  BootstrapOptions bootstrap;                             // intervals over plants
  // Manifest fields to group PSNR/SSIM/coverage by (each grouping reported when ≥ 2 values).
  std::vector<std::string> group_fields = {"n_frames", "preset", "selection", "species"};
  bool compute_ssim = true;       // SSIM of held-out maps against their images (slower)
  int sparsification_steps = 100; // AUSE curve resolution, ≥ 2

  // True when the options are usable; otherwise writes why to `error` (if not null).
  bool IsValid(std::string* error) const;
  // The options as JSON.
  Json ToJson() const;
};

// Fold of each of `n` items: a seeded random partition into min(k, n) folds whose sizes differ
// by at most one. InvariantError for n < 0 or k < 1.
std::vector<int> AssignFolds(int n, int k, uint64_t seed);

// Image quality and cost of one plant.
struct PlantQuality {
  double psnr = 0.0;            // held-out PSNR, dB (train_summary.json; NaN when unknown)
  double ssim = 0.0;            // mean held-out SSIM of the maps (NaN when not computed)
  int ssim_views = 0;           // views in the SSIM mean
  double train_seconds = 0.0;   // train_summary.json "seconds" (NaN when unknown)
  int64_t iterations = 0;       // train_summary.json "iterations"
  std::string preset;           // train_summary.json "preset"
  std::string note;             // why something is missing
};

// One method's metrics on one test plant.
struct PlantMethodMetrics {
  std::string method;              // IntervalMethod name
  std::vector<double> coverage;    // per α (ProtocolOptions::alphas)
  std::vector<double> width;       // mean interval width per α (+∞ possible)
  std::vector<double> scale;       // q per α from that fold's calibration plants
  std::vector<double> reliability; // empirical coverage at ConfidenceLevels()
  double ece = 0.0;                // on this plant
  double ause = 0.0;               // on this plant
  double nll = 0.0;                // on this plant
};

// Everything about one benchmark plant.
struct PlantResult {
  std::string name;                          // plant name
  std::string role;                          // manifest role
  Json fields;                               // manifest entry (with defaults)
  int fold = -1;                             // test fold (-1: no residuals, not in the folds)
  int64_t rays = 0;                          // residual rays
  PlantQuality quality;                      // PSNR, SSIM, time
  std::vector<PlantMethodMetrics> methods;   // one per standard method (empty without residuals)
  conformal::SparsificationCurve sparsification_total;      // by U_total
  conformal::SparsificationCurve sparsification_aleatoric;  // by U_al
  conformal::SparsificationCurve sparsification_epistemic;  // by U_ep
};

// A statistic over plants: mean with its bootstrap interval, plus extremes.
struct OverPlants {
  BootstrapInterval mean;  // mean over plants and its 95 % bootstrap interval
  double min = 0.0;        // worst plant
  double max = 0.0;        // best plant
  int n = 0;               // plants with a finite value
};

// A method's metric at one α over all test plants.
struct MethodAlphaSummary {
  double alpha = 0.0;
  double pooled_coverage = 0.0;  // covered rays / rays over all test plants (ray-weighted)
  OverPlants coverage;           // per-plant coverage
  OverPlants width;              // per-plant mean width (plants with an infinite width excluded)
  int infinite_width_plants = 0; // plants whose interval was unbounded (q = +∞)
  // Wilcoxon signed-rank of |coverage − (1−α)| of this method vs "mc_dropout", per plant
  // (two-sided); absent (n = 0) for mc_dropout itself.
  WilcoxonResult vs_uncalibrated;
  // Fraction of plants with coverage ≥ 1 − α − 0.05.
  double plants_within_5_points = 0.0;
};

// A method over all plants.
struct MethodSummary {
  std::string method;
  std::vector<MethodAlphaSummary> at_alpha;  // per α
  OverPlants ece, ause, nll;                 // per-plant metrics
  std::vector<double> mean_reliability;      // mean over plants at ConfidenceLevels()
};

// One value of a grouping field.
struct GroupRow {
  std::string value;               // the field's value as text
  int plants = 0;                  // plants with this value
  OverPlants psnr, ssim;           // image quality
  OverPlants train_seconds;        // cost
  OverPlants conformal_coverage;   // conformal per-plant coverage at α = 0.10 (or the first α)
  OverPlants mc_dropout_coverage;  // uncalibrated per-plant coverage at the same α
};

// A grouping of the plants by one manifest field.
struct Grouping {
  std::string field;            // e.g. "n_frames"
  std::vector<GroupRow> rows;   // one per value, sorted (numerically when all are numbers)
  // Wilcoxon is not paired across groups; for two groups the bootstrap intervals are compared.
};

// The result of the protocol.
struct ProtocolResult {
  std::string benchmark;                    // name
  std::filesystem::path benchmark_dir;      // folder
  ProtocolOptions options;                  // as run (folds possibly reduced)
  int folds_used = 0;                       // min(K, plants with residuals)
  std::vector<PlantResult> plants;          // every plant
  std::vector<MethodSummary> methods;       // empty when < 2 plants have residuals
  OverPlants psnr, ssim;                    // over all plants
  std::vector<Grouping> groupings;          // fields with ≥ 2 values
  conformal::SparsificationCurve mean_sparsification_total;      // mean over plants
  conformal::SparsificationCurve mean_sparsification_aleatoric;  // mean over plants
  conformal::SparsificationCurve mean_sparsification_epistemic;  // mean over plants
  std::vector<std::string> notes;           // what could not be computed and why
  double seconds = 0.0;                     // wall time

  // Index into `methods` of a method name, or -1.
  int MethodIndex(const std::string& name) const;
  // Index of α in options.alphas closest to `alpha`.
  int AlphaIndex(double alpha) const;
  // Everything as JSON (infinite values as "inf", NaN as null).
  Json ToJson() const;
};

// Progress lines ("fold 2/5: 3 test plants, 9 calibration plants").
using ProtocolProgress = std::function<void(const std::string& line)>;

// Runs the protocol. UserError for invalid options or a residual file that cannot be read
// (naming the file); plants without residuals are reported (PSNR/SSIM only) and noted.
ProtocolResult RunProtocol(const Benchmark& benchmark, const ProtocolOptions& options,
                           const ProtocolProgress& progress = nullptr);

// The held-out SSIM and PSNR of a plant's maps: each held-out view of maps/uncertainty.json,
// `<stem>_rgb.tiff` against its ground-truth image (found relative to poses/, the project or
// frames/; downscaled by an integer factor to the render size). NaN with `note` set when the
// maps or images are not there.
struct HeldoutImageMetrics {
  double ssim = 0.0;  // mean over views (NaN: none)
  double psnr = 0.0;  // mean over views (NaN: none)
  int views = 0;      // views compared
  std::string note;   // why none, if none
};
// Computes HeldoutImageMetrics for the project `plant_dir`; never throws for missing files.
HeldoutImageMetrics ComputeHeldoutImageMetrics(const std::filesystem::path& plant_dir);

// Parses "0.05,0.1,0.15" into levels; UserError naming `option` for an item that is not a
// number (the range is checked by the options' IsValid).
std::vector<double> ParseAlphaList(const std::string& text, const std::string& option = "--alpha");

// OverPlants of `values` (non-finite values are ignored; none left: NaN mean, n = 0).
OverPlants SummarizeOverPlants(const std::vector<double>& values, const BootstrapOptions& options);

}  // namespace plantnerf::eval
