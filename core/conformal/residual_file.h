// The per-plant residual file: what the uncertainty stage writes for each held-out view set of a
// plant, and what calibration and coverage read. One file per plant, by convention
// `<plant>/maps/residuals.bin` (ResidualFilePath). Little-endian binary:
//
//   char[8]   magic "PNRESID1"
//   uint32    version (1, 2 or 3)
//   uint32    floats per ray (8)
//   uint64    n, the number of rays
//   uint32    version 3 only: columns present (bit 0 region labels, bit 1 plant flags)
//   uint32    version 3 only: reserved (0)
//   float32[n·8]  per ray: pred r, g, b, true r, g, b, U_al, U_ep
//   uint8[n]      version 2, and version 3 with bit 0: per ray region label (0 = none /
//                 background; the synth labels of core/synth/regions.h RegionLabel: 1 leaf
//                 surface, 2 leaf edge, 3 stem, 4 fruit/flower, 5 occluded)
//   uint8[n]      version 3 with bit 1: per ray plant flag from the view's plant mask
//                 (1 = plant ray, 0 = background ray)
//
// Colours are linear RGB in [0, 1] as rendered / as in the held-out image; U_al and U_ep are the
// per-ray variances of core/uncertainty (U_total = U_al + U_ep). Which rays are included (every
// pixel of the held-out views, or a sample) is the writer's choice; calibration treats them all
// as one plant. A file without plant flags is written as version 1 (no region labels either;
// byte-identical to files of before version 2) or 2 (region labels); a file with plant flags is
// version 3. All three versions are read.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "core/conformal/scores.h"

namespace plantnerf::conformal {

// Newest version WriteResidualFile writes (with plant flags); files without them are v1 or v2.
inline constexpr uint32_t kResidualFileVersion = 3;

// `plant_dir`/maps/residuals.bin.
std::filesystem::path ResidualFilePath(const std::filesystem::path& plant_dir);

// Writes a residual file atomically from interleaved RGB arrays (3 floats per ray) and per-ray
// U_al, U_ep, and — when `regions` is not empty — one region label per ray, and — when `plant`
// is not empty — one plant flag per ray (0 or 1). Without plant flags the file is version 2
// (labels) or 1 (none), as before; with them, version 3. Sizes must agree and values be finite
// with U ≥ 0 and flags 0 or 1 (UserError naming `path`).
void WriteResidualFile(const std::filesystem::path& path, std::span<const float> pred_rgb,
                       std::span<const float> true_rgb, std::span<const float> u_al,
                       std::span<const float> u_ep, std::span<const uint8_t> regions = {},
                       std::span<const uint8_t> plant = {});

// Everything a residual file holds.
struct ResidualFileData {
  PlantResiduals residuals;      // errors, U_al, U_ep
  std::vector<uint8_t> regions;  // one label per ray; empty when the file has none (version 1)
  std::vector<uint8_t> plant;    // one plant flag per ray (1 plant, 0 background; version 3
                                 // from masks); empty when the file has none
  uint32_t version = 0;          // the file's version
};

// Reads a residual file of either version. Throws UserError naming the file for a missing file,
// a bad header, an unknown version, a wrong size, or non-finite / negative values.
ResidualFileData ReadResidualFileData(const std::filesystem::path& path, const std::string& plant);

// Reads a residual file into PlantResiduals named `plant` (region labels, if any, are dropped).
// Throws as ReadResidualFileData.
PlantResiduals ReadResidualFile(const std::filesystem::path& path, const std::string& plant);

// Reads ResidualFilePath(plant_dir); the plant is named after the folder.
PlantResiduals ReadPlantResiduals(const std::filesystem::path& plant_dir);

// ReadResidualFileData of ResidualFilePath(plant_dir); the plant is named after the folder.
ResidualFileData ReadPlantResidualData(const std::filesystem::path& plant_dir);

}  // namespace plantnerf::conformal
