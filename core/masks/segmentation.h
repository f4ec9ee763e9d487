// Automatic plant segmentation of one image, for frames that come without a mask:
//  * a colour index on normalised rgb (r = R/(R+G+B), …): ExG = 2g − r − b, or ExG − ExR =
//    3g − 2.4r − b, thresholded by Otsu; dark pixels (chromaticity is noise there) are background;
//  * a border-colour background model for plants that are not green: the image border is
//    background in an orbit capture, so a pixel's distance to the border's median colour,
//    thresholded by Otsu, separates the plant;
//  * each followed by a morphological clean-up (close, small regions dropped).
// "best" takes the border model when the border is a plain backdrop (its noise floor is low) and
// the model gives a plausible plant (fraction and class contrast in the options' ranges), else
// the colour index when it is plausible, else the border model when it is, else no plant.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "core/io/mask_io.h"
#include "core/masks/mask_options.h"

namespace plantnerf::masks {

// Otsu's threshold of `values` over a `bins`-bin histogram of [min, max]: the threshold t that
// maximises the between-class variance of {v ≤ t} and {v > t}.
struct OtsuResult {
  double threshold = 0;     // values above it form the upper class
  double separability = 0;  // between-class variance / total variance, in [0, 1]
  double mean_below = 0;    // mean of the lower class
  double mean_above = 0;    // mean of the upper class
  bool ok = false;          // false when there are fewer than 2 distinct values
};
OtsuResult OtsuThreshold(const std::vector<float>& values, int bins = 256);

// Ridler–Calvard (isodata) refinement from `start`: t ← (mean of {v ≤ t} + mean of {v > t}) / 2
// until it moves less than 1e-6 of the range (at most 50 steps). With classes of very unequal
// size Otsu's threshold sits inside the big class's tail; the midpoint puts a pixel half covered
// by the plant on the threshold, as anti-aliased and motion-blurred edges need.
OtsuResult MidpointThreshold(const std::vector<float>& values, const OtsuResult& start);

// The colour index of every pixel of an 8-bit BGR image (row-major, one float per pixel) for
// `method` "exg" or "exg_exr"; pixels darker than `dark_level` get NaN (not used).
std::vector<float> ColourIndex(const cv::Mat& bgr8, const std::string& method, double dark_level);

// Each pixel's Euclidean rgb distance (in [0, √3], rgb in [0, 1]) to the median colour of the
// image's border band of width max(2, border_fraction · shorter side). `noise_floor` (if not
// null) receives median + k · 1.4826 · MAD of the band's own distances with k = noise_k: the
// distance the background itself reaches (0 when noise_k is 0).
std::vector<float> BorderDistance(const cv::Mat& bgr8, double border_fraction,
                                  double noise_k = 0, double* noise_floor = nullptr);

// Closes the mask with a disc of `radius_px` (0: skipped; fills pinholes and hairline gaps) and
// drops connected plant regions smaller than `min_component_fraction` of the image (specks). No
// opening: it would cut stems one or two pixels wide.
void CleanUpMask(Mask* mask, int radius_px, double min_component_fraction);

// One automatic mask and how it was found.
struct SegmentationResult {
  Mask mask;                  // empty plant (all 0) when no method found a plausible plant
  std::string method;         // "exg", "exg_exr", "border" or "none" (no plausible plant)
  double plant_fraction = 0;  // PlantFraction(mask)
  double threshold = 0;       // the Otsu threshold of the method used
  double contrast = 0;        // plant class mean minus background class mean of that method
  std::string note;           // why a method was not taken ("exg: plant fraction 0.95 > 0.9")
};

// Segments an 8-bit BGR (or BGRA, alpha ignored) image with options.method. Never throws for an
// image without a plant: the result is then method "none" with an empty plant.
SegmentationResult SegmentImage(const cv::Mat& bgr8, const MaskOptions& options);

}  // namespace plantnerf::masks
