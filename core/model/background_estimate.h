// The colour behind the plant, read from the training images: the per-channel median of the
// pixels in a thin band along every image border (orbit captures keep the plant in the middle,
// so the border is backdrop, wall or floor). Training composites rays that leave the scene box
// over one colour; a wrong one (black behind a white backdrop) makes the field paint the
// backdrop into the box, which costs PSNR and samples per ray. Used when neither the user nor
// the preset sets a background.
#pragma once

#include <array>
#include <string>

#include "core/model/training_data.h"

namespace plantnerf::model {

// How the border band is read.
struct BackgroundEstimateOptions {
  double border_fraction = 0.03;  // band width as a fraction of the shorter image side (> 0, ≤ 0.25)
  int max_views = 16;             // training views read, evenly spaced (≥ 1)
  double near_tolerance = 0.1;    // a border pixel "agrees" when every channel is this close

  // Checks the ranges above.
  bool IsValid(std::string* error = nullptr) const;
};

// What was found.
struct BackgroundEstimate {
  std::array<float, 3> rgb{0.0f, 0.0f, 0.0f};  // per-channel median of the border pixels
  double agreement = 0.0;  // fraction of border pixels within near_tolerance of `rgb` (1: a
                           // uniform backdrop; low: a cluttered room, the median is a compromise)
  int64_t pixels = 0;      // border pixels read
  // One line for logs and summaries.
  std::string Describe() const;
};

// The median border colour of the training views of `data` (all views when there are no
// training views). Returns black with pixels = 0 for data without views.
BackgroundEstimate EstimateBackground(const TrainingData& data,
                                      const BackgroundEstimateOptions& options = {});

}  // namespace plantnerf::model
