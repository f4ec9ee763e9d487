// The pixel cap of images (image.h): a small file may declare 20000x20000 (a decompression bomb,
// 4.8 GB as float RGB). LoadImage and ReadImageSize read the PNG / JPEG header first and refuse an
// image above the cap without decoding it.
#pragma once

#include <cstdint>
#include <filesystem>

#include "core/io/image.h"

namespace plantnerf {

// The default cap: 100 megapixels per frame (1.2 GB as float RGB).
constexpr int64_t kDefaultMaxImagePixels = 100'000'000;
// Sets the cap for the process (the CLI's --max-image-pixels); ≤ 0 restores the default.
void SetMaxImagePixels(int64_t max_pixels);
// The cap now in force.
int64_t MaxImagePixels();
// Throws UserError naming `path`, its size and the cap when `size` is empty or above the cap.
void CheckImagePixels(const std::filesystem::path& path, const ImageSize& size);

}  // namespace plantnerf
