// Plant masks as files: finding a frame's mask beside its image, reading one (any image format;
// non-zero = plant), taking one from an image's alpha channel, saving one (8-bit PNG, 255 =
// plant, written atomically), and comparing two (IoU). The sources a dataset can name are listed
// in docs/formats.md ("Masks"); core/masks turns them into one mask per frame.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/io/dataset.h"

namespace plantnerf {

// A binary plant mask: 0 = not plant, 255 = plant, row-major, one byte per pixel.
struct Mask {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  // width·height values, 0 or 255

  Mask() = default;
  // An all-background mask of the given size.
  Mask(int width, int height)
      : width(width), height(height), pixels(static_cast<size_t>(width) * height, 0) {}
  bool empty() const { return pixels.empty(); }
  // True when pixel (x, y) is plant.
  bool at(int x, int y) const { return pixels[static_cast<size_t>(y) * width + x] != 0; }
};

// The fraction of plant pixels in [0, 1] (0 for an empty mask).
double PlantFraction(const Mask& mask);

// Intersection over union of the plant pixels of two masks of the same size (1 when both are
// all background). Throws InvariantError when the sizes differ.
double MaskIoU(const Mask& a, const Mask& b);

// The mask file for an image in folder `dir`: `<stem>.<ext>` for any image extension (png, jpg,
// jpeg, tif, tiff, bmp, webp; either case), then COLMAP's `<image file name>.png`, then
// `<stem>_mask.<ext>`. `image_file` is the image's file name ("00012_rgb.jpg"). Empty when none.
std::filesystem::path FindMaskFile(const std::filesystem::path& dir,
                                   const std::filesystem::path& image_file);

// The folder where a frame's mask is looked for by default: `masks/` beside the image's folder
// (<root>/images/x.jpg → <root>/masks), as nerfstudio and the synth plants lay it out.
std::filesystem::path DefaultMaskFolder(const std::filesystem::path& image_path);

// Sets mask_path (and clears mask_marks_background) of every frame that has a file in `dir`
// (FindMaskFile); with `overwrite` false a frame that already names a mask keeps it. Returns how
// many frames got a mask from `dir`. A missing `dir` finds none.
int AttachMaskFolder(Dataset* dataset, const std::filesystem::path& dir, bool overwrite);

// Attaches each frame's DefaultMaskFolder mask where the reader gave none (LoadDataset does this).
int AttachDefaultMaskFolders(Dataset* dataset);

// Reads a mask file. A pixel is plant when any colour channel is non-zero (16-bit and float
// files alike); with `marks_background` the file is a (soft) background coverage and a pixel is
// plant where it is below full coverage (ROMI's anti-aliased `background` channel: its inverse,
// non-zero = plant, is the union of the organ channels). Throws
// UserError naming the path when it is missing or cannot be decoded.
Mask LoadMaskFile(const std::filesystem::path& path, bool marks_background = false);

// The mask given by an image's alpha channel (alpha > 0.5 of its maximum = plant), or nullopt
// when the image has no alpha channel or its alpha is the same everywhere (it says nothing).
// Throws UserError naming the path when the image cannot be decoded.
std::optional<Mask> MaskFromImageAlpha(const std::filesystem::path& image_path);

// Saves a mask as an 8-bit grey PNG (255 = plant) through a temp file renamed into place.
// Throws UserError when the file cannot be written.
void SaveMaskPng(const std::filesystem::path& path, const Mask& mask);

}  // namespace plantnerf
