// The evaluation protocol of a synth benchmark (paper §4.1, §4.3; issue 9): plant-wise K-fold
// calibration. A benchmark is a batch folder — `<bench>/manifest.json` with
// {"name", "defaults": {…}, "plants": [{"name", "role", …}]} and `<bench>/<name>/` a plant
// project — or, without a manifest, every subfolder that is a plant project.
//
// Per plant the protocol reads maps/residuals.bin (core/conformal/residual_file.h),
// model/train_summary.json (held-out PSNR, time, iterations) and, when the maps and the
// held-out images are there, the SSIM of the rendered mean colour against the image.
//
// A plant's configuration is the values of its configuration fields ("n_frames", "selection",
// "preset", "variant"; those it has). Folds are assigned to BASE plants (manifest "base_plant":
// the same procedural plant across configurations; the plant's own name without one), a seeded
// random partition into K folds whose sizes differ by at most one, so the assignment is the same
// in every configuration. Within each configuration, for fold k the plants of fold k are the test
// plants and the other plants of THAT configuration calibrate (core/conformal EvaluateMethods with
// every standard method: conformal, plant-level CRC, uncalibrated MC-Dropout, aleatoric-only,
// epistemic-only). Each plant is a test plant exactly once, so every plant gets one value of each
// metric (coverage and width at each α, ECE, AUSE, NLL); the plant is the unit of the bootstrap
// 95 % intervals and of the Wilcoxon signed-rank tests.
//
// The reference configuration (N = 30, VISAR, fast, full, as far as the plants have those fields;
// else the largest configuration) gives the method summaries (paper Tables 5, 9), the image
// quality (Table 3) and the per-region table (Table 11: residual files with region labels). A
// grouping by a field (Tables 6, 7, 10) takes the plants that agree with the reference in every
// OTHER configuration field, one row per value, and tests each row against the reference row with
// a Wilcoxon signed-rank test paired by base plant (PSNR and conformal coverage at α = 0.10).
//
// Real projects (no ground truth beyond their images) get PSNR/SSIM and coverage / width at each
// α (a) within the scene: the held-out views split in two, calibrate on one half and test on the
// other, and (b) across domains: calibrated on every reference-configuration benchmark plant.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/conformal/metrics.h"
#include "core/conformal/scores.h"
#include "core/conformal/strata.h"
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
  std::vector<BenchmarkPlant> real;    // real projects (AddRealProject), not in the folds
};

// True when `dir` looks like a plant project: it has model/, maps/ or project.json.
bool IsPlantProject(const std::filesystem::path& dir);

// Reads a benchmark. UserError naming the path when the folder is missing, the manifest is
// malformed (naming the key), a manifest plant's folder is missing, or there are no plants.
Benchmark LoadBenchmark(const std::filesystem::path& dir);

// Adds the project `dir` to `bench` as a real plant (named after the folder; role "real").
// UserError naming the folder when it is missing or has no maps/residuals.bin.
void AddRealProject(Benchmark* bench, const std::filesystem::path& dir);

// Options of the protocol.
struct ProtocolOptions {
  int folds = 5;                                          // K of the plant-wise K-fold, ≥ 2
  std::vector<double> alphas = {0.05, 0.10, 0.15, 0.20};  // miscoverage levels, each in (0, 1)
  double epsilon = conformal::kDefaultEpsilon;            // ε of the scores, in (0, 1]
  uint64_t seed = 20261214;                               // fold assignment seed
  BootstrapOptions bootstrap;                             // intervals over plants
  // Manifest fields to group PSNR/SSIM/coverage by (each grouping reported when ≥ 2 values).
  std::vector<std::string> group_fields = {"n_frames", "preset", "selection", "variant", "species"};
  // Fields that make a configuration (folds run within one).
  std::vector<std::string> config_fields = {"n_frames", "selection", "preset", "variant"};
  // The reference configuration, as field → value text.
  std::map<std::string, std::string> reference = {
      {"n_frames", "30"}, {"selection", "visar"}, {"preset", "fast"}, {"variant", "full"}};
  std::string pair_field = "base_plant";  // the plant across configurations (pairing, folds)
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

// Rays of one region label (core/synth/regions.h) of one test plant.
struct RegionStats {
  int label = 0;                  // 0 none / background, 1 leaf surface … 5 occluded
  int64_t rays = 0;               // rays with the label
  double mean_u_al = 0.0;         // mean U_al of those rays
  double mean_u_ep = 0.0;         // mean U_ep of those rays
  std::vector<double> coverage;   // conformal coverage per α (the plant's fold's q)
};

// One calibration stratum of one test plant (Mondrian split conformal, core/conformal/strata.h):
// "plant" and "background" each under the q̂ of the same stratum of the fold's calibration
// plants, and "plant_pooled_q" / "background_pooled_q" under the one q̂ of all their rays.
struct PlantStratumCoverage {
  std::string stratum;             // see above
  int64_t rays = 0;                // test rays of the stratum on this plant
  int64_t calibration_rays = 0;    // calibration scores behind q̂ (n_s)
  std::vector<double> coverage;    // per α (NaN when the plant has no ray of the stratum)
  std::vector<double> q_hat;       // per α
};

// Everything about one benchmark plant.
struct PlantResult {
  std::string name;                          // plant name
  std::string role;                          // manifest role
  Json fields;                               // manifest entry (with defaults)
  std::string config;                        // "n_frames=30 preset=fast …" (configuration fields)
  std::string base;                          // base plant (pair_field, else the name)
  int fold = -1;                             // test fold (-1: no residuals, not in the folds)
  int64_t rays = 0;                          // residual rays
  PlantQuality quality;                      // PSNR, SSIM, time
  std::vector<PlantMethodMetrics> methods;   // one per standard method (empty without residuals)
  conformal::SparsificationCurve sparsification_total;      // by U_total
  conformal::SparsificationCurve sparsification_aleatoric;  // by U_al
  conformal::SparsificationCurve sparsification_epistemic;  // by U_ep
  std::vector<RegionStats> regions;          // labels present (empty: unlabelled residual file)
  int64_t plant_rays = -1;                   // rays with plant flag 1 (-1: no flags)
  std::vector<PlantStratumCoverage> strata;  // empty: this or a calibration plant has no flags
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

// A paired comparison of a group row against the reference row, by base plant.
struct PairedComparison {
  int pairs = 0;               // base plants in both rows (with finite values)
  OverPlants difference;       // row − reference, per base plant
  WilcoxonResult wilcoxon;     // two-sided signed-rank test of the paired values
};

// One value of a grouping field.
struct GroupRow {
  std::string value;               // the field's value as text
  int plants = 0;                  // plants with this value
  bool reference = false;          // the reference configuration's value
  OverPlants psnr, ssim;           // image quality
  OverPlants train_seconds;        // cost
  OverPlants conformal_coverage;   // conformal per-plant coverage at α = 0.10 (or the first α)
  OverPlants mc_dropout_coverage;  // uncalibrated per-plant coverage at the same α
  OverPlants conformal_width;      // conformal per-plant mean width at that α (finite ones)
  OverPlants ause;                 // per-plant AUSE of U_total
  PairedComparison psnr_vs_reference;      // PSNR (dB) against the reference row
  PairedComparison coverage_vs_reference;  // conformal coverage at α = 0.10 against it
};

// A grouping of the plants by one manifest field.
struct Grouping {
  std::string field;            // e.g. "n_frames"
  std::string reference_value;  // the reference configuration's value ("" for other fields)
  std::vector<GroupRow> rows;   // one per value, sorted (numerically when all are numbers)
};

// A region over the test plants of the reference configuration (Table 11).
struct RegionSummary {
  int label = 0;                 // region label
  std::string name;              // "leaf_surface", …, "none" (background)
  int64_t rays = 0;              // rays over all plants
  OverPlants u_al, u_ep;         // per-plant means
  OverPlants epistemic_fraction; // per-plant mean U_ep / (mean U_al + mean U_ep)
  OverPlants coverage;           // per-plant conformal coverage at α = 0.10
};

// A stratum over the test plants of the reference configuration.
struct StratumSummary {
  std::string stratum;                   // as PlantStratumCoverage
  int plants = 0;                        // test plants with rays of the stratum
  int64_t rays = 0;                      // their rays of the stratum
  std::vector<double> pooled_coverage;   // per α: covered / rays over those plants
  std::vector<OverPlants> coverage;      // per α: per-plant coverage
};

// Coverage and width of two methods on a real plant, per α.
struct RealCalibration {
  std::string description;        // what calibrated and what was tested
  int64_t calibration_rays = 0;   // rays that calibrated
  int64_t test_rays = 0;          // rays tested
  std::vector<PlantMethodMetrics> methods;  // "conformal" and "mc_dropout"
  std::string note;               // why it is missing, if it is
};

// A real project's numbers.
struct RealPlantResult {
  std::string name;              // folder name
  std::filesystem::path dir;     // project
  int64_t rays = 0;              // residual rays
  int heldout_views = 0;         // views in the residual file
  PlantQuality quality;          // PSNR, SSIM
  RealCalibration within;        // half of the held-out views calibrates, the other half tests
  RealCalibration cross;         // the benchmark's reference plants calibrate
};

// The result of the protocol.
struct ProtocolResult {
  std::string benchmark;                    // name
  std::filesystem::path benchmark_dir;      // folder
  ProtocolOptions options;                  // as run (folds possibly reduced)
  int folds_used = 0;                       // min(K, plants with residuals)
  std::vector<PlantResult> plants;          // every plant
  std::string reference_config;             // the reference configuration (see the top)
  std::vector<std::string> configs;         // every configuration, in order of first plant
  std::vector<MethodSummary> methods;       // reference configuration; empty with < 2 plants
  OverPlants psnr, ssim;                    // over the reference configuration's plants
  std::vector<Grouping> groupings;          // fields with ≥ 2 values
  std::vector<RegionSummary> regions;       // Table 11 (empty: no labelled residual file)
  std::vector<StratumSummary> strata;       // plant / background strata (empty: no plant flags)
  std::vector<RealPlantResult> real;        // real projects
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

// The text of a manifest value ("30", "visar"; other JSON as dumped).
std::string FieldText(const Json& value);

// The groupings of `result.plants` by options.group_fields (see the top); needs the plants'
// config, base and methods. Protocol internals, exposed for the tests.
std::vector<Grouping> ComputeGroupings(const ProtocolResult& result);

// Per-region statistics of one test plant: `regions` (one label per ray) over the plant's
// residuals, coverage with the conformal q per α in `conformal`. Empty when `regions` is empty.
std::vector<RegionStats> ComputeRegionStats(const conformal::PlantResiduals& residuals,
                                            const std::vector<uint8_t>& regions,
                                            const PlantMethodMetrics& conformal, double epsilon);

// The strata of one test plant `test` under the fold's `calibration` plants (see
// PlantStratumCoverage); empty unless every plant has plant flags.
std::vector<PlantStratumCoverage> ComputePlantStrata(
    const std::vector<conformal::StratifiedResiduals>& calibration,
    const conformal::StratifiedResiduals& test, const ProtocolOptions& options);

// The strata over the reference configuration's test plants.
std::vector<StratumSummary> SummarizeStrata(const ProtocolResult& result);

// Table 11 rows over the reference configuration's test plants.
std::vector<RegionSummary> SummarizeRegions(const ProtocolResult& result);

// The numbers of a real project (see the top); `calibration` are the benchmark plants that
// calibrate across domains (empty: that part is noted as missing).
RealPlantResult EvaluateRealProject(const BenchmarkPlant& plant,
                                    const std::vector<conformal::PlantResiduals>& calibration,
                                    const ProtocolOptions& options);

}  // namespace plantnerf::eval
