// The per-plant residual file: what the uncertainty stage writes for each held-out view set of a
// plant, and what calibration and coverage read. One file per plant, by convention
// `<plant>/maps/residuals.bin` (ResidualFilePath). Little-endian binary:
//
//   char[8]   magic "PNRESID1"
//   uint32    version (1)
//   uint32    floats per ray (8)
//   uint64    n, the number of rays
//   float32[n·8]  per ray: pred r, g, b, true r, g, b, U_al, U_ep
//
// Colours are linear RGB in [0, 1] as rendered / as in the held-out image; U_al and U_ep are the
// per-ray variances of core/uncertainty (U_total = U_al + U_ep). Which rays are included (every
// pixel of the held-out views, or a sample) is the writer's choice; calibration treats them all
// as one plant.
#pragma once

#include <filesystem>
#include <span>
#include <string>

#include "core/conformal/scores.h"

namespace plantnerf::conformal {

// `plant_dir`/maps/residuals.bin.
std::filesystem::path ResidualFilePath(const std::filesystem::path& plant_dir);

// Writes a residual file atomically from interleaved RGB arrays (3 floats per ray) and per-ray
// U_al, U_ep. Sizes must agree and values be finite with U ≥ 0 (UserError naming `path`).
void WriteResidualFile(const std::filesystem::path& path, std::span<const float> pred_rgb,
                       std::span<const float> true_rgb, std::span<const float> u_al,
                       std::span<const float> u_ep);

// Reads a residual file into PlantResiduals named `plant`. Throws UserError naming the file for a
// missing file, a bad header, a wrong size, or non-finite / negative values.
PlantResiduals ReadResidualFile(const std::filesystem::path& path, const std::string& plant);

// Reads ResidualFilePath(plant_dir); the plant is named after the folder.
PlantResiduals ReadPlantResiduals(const std::filesystem::path& plant_dir);

}  // namespace plantnerf::conformal
