// The calibration store: the sorted non-conformity scores of the calibration plants, on disk, so
// that any later session (the CLI, the viewer's α slider, a batch) can load q̂(α) without the
// calibration plants. A store is a folder (`calibration/` in a project) with two files:
//
//   scores.bin        little-endian binary; 32-byte header then two arrays:
//                       char[8]  magic "PNCALSC1"
//                       uint32   version (1)
//                       uint32   value type (1 = float32)
//                       uint64   n, the number of scores
//                       uint32   number of plants
//                       uint32   reserved (0)
//                       float32[n] scores, ascending
//                       uint16[n]  plant index of each score (into calibration.json "plants")
//   calibration.json  metadata: plants (name, rays), n, ε, uncertainty source, preset, frames per
//                     plant N, score statistics, q̂ at the table's α values, created-at (UTC);
//                     since version 2 also the stratum of scores.bin ("plant", "background" or
//                     "all"), the variance convention of the U's ("per_channel"), a note, and
//                     "strata": every stratum with its n, per-plant rays, q̂ and score file.
//   scores_<s>.bin    version 2: the scores of each further stratum s (Mondrian calibration:
//                     a store calibrated on plant rays keeps the background rays here), in the
//                     format of scores.bin.
//
// Version 1 stores (one pooled stratum, no variance convention) still load: their stratum is
// "all" and their variance convention "" (unknown: a store from before the per-channel
// convention of docs/metrics.md, whose U's may be sums over RGB; LoadCalibrationStore warns).
//
// Both files are written atomically; scores.bin first, so a store interrupted mid-save either
// keeps its old calibration.json (whose n no longer matches: a clear error on load) or is whole.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/conformal/quantile.h"
#include "core/conformal/risk_control.h"
#include "core/conformal/scores.h"
#include "core/conformal/strata.h"
#include "core/util/json.h"

namespace plantnerf::conformal {

// The variance convention this build writes: U_al and U_ep are per-channel variances.
inline constexpr const char* kVarianceConventionPerChannel = "per_channel";

// Options of the calibration stage.
struct CalibrationOptions {
  double epsilon = kDefaultEpsilon;                      // ε of Eq. 6, in (0, 1]
  UncertaintySource source = UncertaintySource::kTotal;  // which U normalises the scores
  std::string preset;        // field preset the plants were trained with
                             // ("fast", …); informative, may be empty
  int frames_per_plant = 0;  // N frames per plant; 0 = unknown
  // Which rays give the store's main q̂ when the plants have plant masks (plant flags): plant
  // rays (default; the background rays are kept as their own stratum), all rays pooled, or
  // background rays (the plant rays kept as their own stratum). Without masks every choice
  // falls back to "all" with a note.
  CalibrationStratum calibrate_on = CalibrationStratum::kPlant;

  // True when the options are usable; otherwise writes why to `error` (if not null).
  bool IsValid(std::string* error) const;
};

// Summary statistics of the stored scores.
struct ScoreStats {
  double min = 0.0;     // smallest score
  double max = 0.0;     // largest score
  double mean = 0.0;    // mean score
  double median = 0.0;  // the ⌈n/2⌉-th smallest score
};

// One further stratum of a store (besides the main one of scores.bin).
struct ScoreStratum {
  std::string name;                      // "background", "plant" or "all"
  std::vector<float> sorted_scores;      // the stratum's scores, ascending
  std::vector<uint16_t> plant_of_score;  // plant index (into metadata.plants) of each score
  std::vector<int64_t> rays_per_plant;   // scores each plant contributed (may be 0)
};

// What calibration.json says besides the scores.
struct CalibrationMetadata {
  int version = 2;                                       // store format version (1 or 2)
  std::string stratum = "all";                           // the rays of scores.bin
  std::string variance_convention = kVarianceConventionPerChannel;  // "" = unknown (version 1)
  std::string note;                                      // e.g. why the store is pooled
  std::vector<std::string> plants;                       // calibration plants, in index order
  std::vector<int64_t> rays_per_plant;                   // scores contributed by each plant
  int64_t n = 0;                                         // total number of scores
  double epsilon = kDefaultEpsilon;                      // ε the scores were computed with
  UncertaintySource source = UncertaintySource::kTotal;  // U the scores were normalised by
  std::string preset;                                    // field preset of the plants
  int frames_per_plant = 0;                              // N frames per plant (0 = unknown)
  ScoreStats stats;                                      // score statistics
  std::string created_at;  // ISO 8601 UTC, e.g. "2026-12-14T18:30:00Z"
};

// A loaded or freshly built store.
struct CalibrationStore {
  CalibrationMetadata metadata;          // see above
  std::vector<float> sorted_scores;      // all scores, ascending
  std::vector<uint16_t> plant_of_score;  // plant index of each sorted score
  std::vector<ScoreStratum> other_strata;  // further strata (Mondrian), e.g. "background"

  // Names of every stratum, the main one first.
  std::vector<std::string> StratumNames() const;
  // q̂ of the stratum `name` (the main one or one of other_strata); UserError when the store has
  // no such stratum.
  ConformalQuantile StratumQuantile(const std::string& name) const;
  // The pooled (ray-level) quantile q̂(α). Copies and re-validates the scores (O(n)): build it
  // once (e.g. when a store is loaded) and query it per α, which is O(1).
  ConformalQuantile Quantile() const;
  // The scores of each plant (in ascending order), for the plant-level guarantee.
  std::vector<PlantScores> PerPlantScores() const;
  // The plant-level CRC threshold λ̂(α).
  PlantRiskControl RiskControl() const;
};

// The result of the calibration stage (printed by `plantnerf calibrate`).
struct CalibrationSummary {
  int num_plants = 0;                   // calibration plants
  int64_t num_scores = 0;               // n
  std::vector<double> alphas;           // α values reported
  std::vector<double> q_hat;            // q̂(α) (may be +∞)
  std::vector<double> plant_threshold;  // λ̂(α) of the plant-level guarantee (may be +∞)
  std::string stratum;                  // the main stratum (q_hat above is its q̂)
  std::vector<std::string> strata;      // every stratum, the main one first
  std::vector<int64_t> strata_n;        // scores per stratum
  std::vector<std::vector<double>> strata_q_hat;  // q̂(α) per stratum
  std::string note;                     // the store's note (e.g. pooled for want of masks)
  std::string message;                  // one line for humans

  // As JSON (infinite values as the string "inf").
  Json ToJson() const;
};

// Builds a store from per-plant scores (validated: NaN / negative scores and empty plants are a
// UserError naming the plant; more than 65535 plants is a UserError). Options must be valid.
// `stratum` names the rays the scores come from (recorded in calibration.json).
CalibrationStore BuildCalibrationStore(const std::vector<PlantScores>& plants,
                                       const CalibrationOptions& options,
                                       const std::string& stratum = "all");

// Adds a further stratum to `store`: `plants` are the same plants in the same order as the
// store's (UserError otherwise); a plant may have no score in it. Scores are validated.
void AddStratum(CalibrationStore* store, const std::string& name,
                const std::vector<PlantScores>& plants);

// Summarises a store at the α values (default: the paper's 0.05, 0.10, 0.15, 0.20).
CalibrationSummary SummarizeCalibration(const CalibrationStore& store,
                                        const std::vector<double>& alphas = {0.05, 0.10, 0.15,
                                                                             0.20});

// Writes `dir`/scores.bin and `dir`/calibration.json atomically (creates `dir`).
void SaveCalibrationStore(const CalibrationStore& store, const std::filesystem::path& dir);

// Loads and validates a store. Throws UserError naming the file for a missing file, a bad
// header, a size mismatch, scores that are NaN, negative or unsorted, or metadata that does not
// match the scores.
CalibrationStore LoadCalibrationStore(const std::filesystem::path& dir);

}  // namespace plantnerf::conformal
