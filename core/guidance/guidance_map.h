// The guidance picture (guidance.png): polar maps side by side of azimuth × elevation around the
// plant: the coverage angle (when measured; the ranking score by default), MC-Dropout U_ep and
// U_al. Angle = azimuth (0 to the right, counter-
// clockwise, as seen from above); radius = elevation, the highest elevation at the centre and the
// lowest at the rim. Each bin is filled with its value on the viridis colormap (range: min…max of
// the bins, written below each map); existing training cameras are white dots; on the panel of
// the ranking score the top-k bins are outlined in red with their rank. CPU drawing with OpenCV.
#pragma once

#include <filesystem>

#include "core/guidance/guidance.h"
#include "core/io/heatmap.h"

namespace plantnerf::guidance {

// Draws the picture (size × 3·size pixels with the coverage panel, size × 2·size without; RGB).
// `size` ≥ 128.
Rgb8Image DrawGuidanceMap(const Guidance& guidance, const GuidanceScene& scene,
                          const GuidanceOptions& options, int size = 400);

// Writes DrawGuidanceMap's picture as PNG, atomically. Throws UserError when it cannot be written.
void WriteGuidanceMap(const std::filesystem::path& path, const Guidance& guidance,
                      const GuidanceScene& scene, const GuidanceOptions& options, int size = 400);

}  // namespace plantnerf::guidance
