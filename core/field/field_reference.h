// Reference outputs of a field on a fixed batch, for checking one backend against another (the
// CUDA field against the CPU one, docs/cuda.md): the inputs (positions, directions, upstream
// gradients), the seeds of the dropout masks and what a field gave for them, written to a file
// on one machine and compared on another (bench/cuda/field_reference.cc).
//
// The table is first drawn uniform in [-0.5, 0.5] from the seed (a fresh one is nearly zero and
// would make every sample alike). Three passes on the same batch, with the frequency annealing
// at `annealing`:
//   off.*    Forward without dropout;
//   train.*  Forward with per-sample masks (train_seed), then Backward of fixed upstream
//            gradients: the MLP gradients and the touched rows of the table gradient;
//   mc.*     Forward with one fixed-pass mask (mc_seed), and DensityAndBeta with the same mask.
//
// File: the line "PLANTNERF-FIELD-REFERENCE 1", a one-line JSON header (config, seeds, the list
// of arrays with their lengths), then the arrays as little-endian float32 (table rows uint32).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/field/field.h"
#include "core/util/json.h"

namespace plantnerf {

// A batch and (once run) a field's outputs on it.
struct FieldReference {
  Json config;                 // the field config (MakeField)
  uint64_t seed = 1;           // parameter seed of the field
  float annealing = 0.6f;      // SetFrequencyAnnealing progress of every pass
  uint64_t train_seed = 11;    // per-sample masks of the train pass
  uint64_t mc_seed = 23;       // fixed-pass mask of the mc pass
  std::map<std::string, std::vector<float>> arrays;  // "positions", ..., "train.grad.trunk", ...
  std::vector<uint32_t> table_rows;                  // touched table rows of the train pass

  // Samples in the batch.
  int64_t NumSamples() const;
};

// A fixed batch of n samples (seeded): points along 32-sample rays through the unit box (a few
// just outside it, so clamping is exercised), unit directions, upstream gradients of σ, rgb, β.
FieldReference MakeFieldReferenceInputs(const Json& field_config, uint64_t seed, int64_t n);

// Runs `field` (built from ref->config and ref->seed, on any device) on the batch and stores
// its outputs in ref->arrays and ref->table_rows. Overwrites the field's table (see above) and
// changes its annealing and gradients.
void RunFieldReference(Field& field, FieldReference* ref);

// Writes `ref` atomically; reads it back (UserError naming the file when it is not one).
void WriteFieldReference(const FieldReference& ref, const std::filesystem::path& path);
FieldReference ReadFieldReference(const std::filesystem::path& path);

// How far one array of a run is from the reference.
struct ReferenceDifference {
  std::string name;
  int64_t count = 0;         // elements compared
  double max_abs_diff = 0;   // max |actual − expected|
  double max_abs_ref = 0;    // max |expected|
  double relative = 0;       // max_abs_diff / max_abs_ref (0 when both are 0; inf on a mismatch
                             // of lengths or of the touched rows)
};

// Every output array of `expected` against `actual` (inputs are skipped), plus "train.grad.rows"
// (the touched rows must be the same set: relative 0 or inf).
std::vector<ReferenceDifference> CompareFieldReferences(const FieldReference& expected,
                                                        const FieldReference& actual);

}  // namespace plantnerf
