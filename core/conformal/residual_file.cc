#include "core/conformal/residual_file.h"

#include <bit>
#include <cstdint>
#include <cmath>
#include <cstring>
#include <vector>

#include "core/util/check.h"
#include "core/util/file.h"

namespace plantnerf::conformal {

namespace {

constexpr char kMagic[8] = {'P', 'N', 'R', 'E', 'S', 'I', 'D', '1'};
constexpr uint32_t kFloatsPerRay = 8;
constexpr size_t kHeaderBytes = 24;
// Version 3 adds a uint32 column mask and a reserved uint32 to the header.
constexpr size_t kHeaderBytesV3 = 32;
constexpr uint32_t kColumnRegions = 1u;
constexpr uint32_t kColumnPlant = 2u;
// Region labels are synth::RegionLabel values 0 (none) to 5 (occluded).
constexpr int kMaxRegionLabel = 5;
// A stored colour beyond this magnitude is a corrupt file (colours lie in [0, 1]).
constexpr float kMaxAbsColour = 10.0f;
static_assert(std::endian::native == std::endian::little, "residuals.bin is little-endian");

template <typename T>
void Append(std::string* out, const T& v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

}  // namespace

std::filesystem::path ResidualFilePath(const std::filesystem::path& plant_dir) {
  return plant_dir / "maps" / "residuals.bin";
}

void WriteResidualFile(const std::filesystem::path& path, std::span<const float> pred_rgb,
                       std::span<const float> true_rgb, std::span<const float> u_al,
                       std::span<const float> u_ep, std::span<const uint8_t> regions,
                       std::span<const uint8_t> plant) {
  // Validates sizes and values, naming the file.
  (void)MakePlantResiduals("", pred_rgb, true_rgb, u_al, u_ep, path.string());
  const uint64_t n = u_al.size();
  if (!regions.empty() && regions.size() != n) {
    throw UserError(path.string(), "region labels do not match the rays",
                    fmt::format("{} labels", regions.size()), fmt::format("{} (one per ray)", n));
  }
  if (!plant.empty() && plant.size() != n) {
    throw UserError(path.string(), "plant flags do not match the rays",
                    fmt::format("{} flags", plant.size()), fmt::format("{} (one per ray)", n));
  }
  for (size_t j = 0; j < plant.size(); ++j) {
    if (plant[j] > 1) {
      throw UserError(path.string(), fmt::format("ray {} has a bad plant flag", j),
                      std::to_string(plant[j]), "0 (background) or 1 (plant)");
    }
  }
  const uint32_t version = !plant.empty() ? 3u : !regions.empty() ? 2u : 1u;
  std::string bytes;
  bytes.reserve(kHeaderBytesV3 + n * kFloatsPerRay * sizeof(float) + regions.size() + plant.size());
  bytes.append(kMagic, sizeof(kMagic));
  Append(&bytes, version);
  Append(&bytes, kFloatsPerRay);
  Append(&bytes, n);
  if (version >= 3) {
    Append(&bytes, (regions.empty() ? 0u : kColumnRegions) | kColumnPlant);
    Append(&bytes, uint32_t{0});
  }
  for (uint64_t j = 0; j < n; ++j) {
    const float ray[kFloatsPerRay] = {pred_rgb[3 * j],
                                      pred_rgb[3 * j + 1],
                                      pred_rgb[3 * j + 2],
                                      true_rgb[3 * j],
                                      true_rgb[3 * j + 1],
                                      true_rgb[3 * j + 2],
                                      u_al[j],
                                      u_ep[j]};
    bytes.append(reinterpret_cast<const char*>(ray), sizeof(ray));
  }
  bytes.append(reinterpret_cast<const char*>(regions.data()), regions.size());
  bytes.append(reinterpret_cast<const char*>(plant.data()), plant.size());
  WriteFileAtomic(path, bytes);
}

ResidualFileData ReadResidualFileData(const std::filesystem::path& path,
                                      const std::string& plant) {
  RequireFile(path, "residual file");
  const std::string bytes = ReadFileToString(path);
  const std::string where = path.string();
  if (bytes.size() < kHeaderBytes || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    throw UserError(where, "not a residual file (bad header)",
                    fmt::format("{} bytes", bytes.size()), "magic PNRESID1 and a 24-byte header");
  }
  uint32_t version = 0, floats = 0;
  uint64_t n = 0;
  std::memcpy(&version, bytes.data() + 8, 4);
  std::memcpy(&floats, bytes.data() + 12, 4);
  std::memcpy(&n, bytes.data() + 16, 8);
  if (version < 1 || version > kResidualFileVersion || floats != kFloatsPerRay) {
    throw UserError(where, "unsupported residual file version or layout",
                    fmt::format("version {}, {} floats per ray", version, floats),
                    fmt::format("version 1 … {}, 8 floats per ray", kResidualFileVersion));
  }
  // Version 3: a longer header naming the byte columns that follow the floats.
  uint32_t columns = version == 2 ? kColumnRegions : 0u;
  size_t header = kHeaderBytes;
  if (version >= 3) {
    header = kHeaderBytesV3;
    if (bytes.size() < header) {
      throw UserError(where, "residual file has the wrong size (truncated header)",
                      fmt::format("{} bytes", bytes.size()), "a 32-byte version 3 header");
    }
    std::memcpy(&columns, bytes.data() + 24, 4);
    if ((columns & ~(kColumnRegions | kColumnPlant)) != 0) {
      throw UserError(where, "unknown residual file columns", fmt::format("mask {}", columns),
                      "bit 0 (region labels) and bit 1 (plant flags) only");
    }
  }
  const bool has_regions = (columns & kColumnRegions) != 0;
  const bool has_plant = (columns & kColumnPlant) != 0;
  // Checked: a corrupt n (2^59 + 10) must not wrap the size below (and allocate max_size()).
  const uint64_t bytes_per_ray =
      kFloatsPerRay * sizeof(float) + (has_regions ? 1 : 0) + (has_plant ? 1 : 0);
  if (n > (bytes.size() - header) / bytes_per_ray) {
    throw UserError(where, "residual file has the wrong size (truncated or corrupt)",
                    fmt::format("{} bytes", bytes.size()),
                    fmt::format("{} bytes each for the {} rays the header declares", bytes_per_ray,
                                n));
  }
  const size_t label_bytes = has_regions ? n : 0;
  const size_t plant_bytes = has_plant ? n : 0;
  const size_t expected = header + n * kFloatsPerRay * sizeof(float) + label_bytes + plant_bytes;
  if (bytes.size() != expected) {
    throw UserError(where, "residual file has the wrong size (truncated or corrupt)",
                    fmt::format("{} bytes", bytes.size()),
                    fmt::format("{} bytes for {} rays", expected, n));
  }
  std::vector<float> raw(n * kFloatsPerRay);
  std::memcpy(raw.data(), bytes.data() + header, raw.size() * sizeof(float));
  std::vector<float> pred(3 * n), truth(3 * n), u_al(n), u_ep(n);
  for (uint64_t j = 0; j < n; ++j) {
    const float* r = raw.data() + j * kFloatsPerRay;
    for (int c = 0; c < 6; ++c) {  // colours lie in [0, 1]; far outside is a corrupt file
      if (!(std::abs(r[c]) <= kMaxAbsColour)) {
        throw UserError(where, fmt::format("ray {} has a colour far outside [0, 1]", j),
                        fmt::format("{}", r[c]),
                        fmt::format("colours within ±{} (values are in [0, 1])", kMaxAbsColour));
      }
    }
    for (int c = 0; c < 3; ++c) {
      pred[3 * j + c] = r[c];
      truth[3 * j + c] = r[3 + c];
    }
    u_al[j] = r[6];
    u_ep[j] = r[7];
  }
  ResidualFileData data;
  data.version = version;
  data.residuals = MakePlantResiduals(plant, pred, truth, u_al, u_ep, where);
  const char* labels = bytes.data() + header + raw.size() * sizeof(float);
  data.regions.assign(labels, labels + label_bytes);
  data.plant.assign(labels + label_bytes, labels + label_bytes + plant_bytes);
  for (size_t j = 0; j < data.plant.size(); ++j) {
    if (data.plant[j] > 1) {
      throw UserError(where, fmt::format("ray {} has a bad plant flag", j),
                      std::to_string(data.plant[j]), "0 (background) or 1 (plant)");
    }
  }
  for (size_t j = 0; j < data.regions.size(); ++j) {
    if (data.regions[j] > kMaxRegionLabel) {
      throw UserError(where, fmt::format("ray {} has an unknown region label", j),
                      std::to_string(data.regions[j]),
                      fmt::format("0 … {} (none, leaf surface, leaf edge, stem, fruit, occluded)",
                                  kMaxRegionLabel));
    }
  }
  return data;
}

PlantResiduals ReadResidualFile(const std::filesystem::path& path, const std::string& plant) {
  return std::move(ReadResidualFileData(path, plant).residuals);
}

namespace {
// "plant/" → "plant".
std::filesystem::path PlantFolder(const std::filesystem::path& plant_dir) {
  return plant_dir.filename().empty() ? plant_dir.parent_path() : plant_dir;
}
}  // namespace

PlantResiduals ReadPlantResiduals(const std::filesystem::path& plant_dir) {
  const std::filesystem::path dir = PlantFolder(plant_dir);
  return ReadResidualFile(ResidualFilePath(dir), dir.filename().string());
}

ResidualFileData ReadPlantResidualData(const std::filesystem::path& plant_dir) {
  const std::filesystem::path dir = PlantFolder(plant_dir);
  return ReadResidualFileData(ResidualFilePath(dir), dir.filename().string());
}

}  // namespace plantnerf::conformal
