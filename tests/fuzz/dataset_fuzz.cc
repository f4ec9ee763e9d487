// Dataset readers: transforms.json, COLMAP text and binary models, ROMI scans, each through
// LoadDataset (format detection, the reader, CheckDataset, scene bounds) as `plantnerf info` and
// `train` read them. Image files are not required (they are not part of the input).
#include "core/io/dataset.h"
#include "tests/fuzz/fuzz_targets.h"

namespace plantnerf::fuzz {
namespace {

LoadDatasetOptions NoImageChecks() {
  LoadDatasetOptions options;
  options.check_images_exist = false;
  options.check_image_size = false;
  return options;
}

// Writes the sections into a fresh folder and loads the dataset from `entry` below it.
int LoadFromSections(const uint8_t* data, size_t size, const std::string& tag,
                     const std::string& primary, const std::string& entry) {
  QuietLogs();
  const std::filesystem::path& dir = ScratchDir(tag);
  WriteSections(dir, SplitSections({reinterpret_cast<const char*>(data), size}, primary));
  RunReader([&] { (void)LoadDataset(entry.empty() ? dir : dir / entry, NoImageChecks()); });
  return 0;
}

}  // namespace

int FuzzTransformsJson(const uint8_t* data, size_t size) {
  QuietLogs();
  const std::filesystem::path file = ScratchDir("transforms") / "transforms.json";
  WriteBytes(file, {reinterpret_cast<const char*>(data), size});
  RunReader([&] { (void)LoadDataset(file, NoImageChecks()); });
  return 0;
}

int FuzzColmapText(const uint8_t* data, size_t size) {
  return LoadFromSections(data, size, "colmap-text", "cameras.txt", "");
}

int FuzzColmapBinary(const uint8_t* data, size_t size) {
  return LoadFromSections(data, size, "colmap-binary", "cameras.bin", "");
}

int FuzzRomi(const uint8_t* data, size_t size) {
  return LoadFromSections(data, size, "romi", "metadata/images/00000_rgb.json", "");
}

}  // namespace plantnerf::fuzz
