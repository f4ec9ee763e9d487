// What the trainer learns from: the images of a dataset (downscaled on load), split into
// training and held-out views, with per-camera pixel-direction tables (undistortion done once),
// the scene box that maps the world into the field's unit box, and a seeded ray-batch sampler.
//
// Memory: colours are stored as 16-bit (exact for 8-bit sources, 1/65535 steps otherwise) and
// rays are not stored per pixel: each camera has one table of unit directions in the camera
// frame, rotated into the world when a batch is drawn. 50 frames at 1080p take ~620 MB.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/geometry/aabb.h"
#include "core/geometry/camera.h"
#include "core/geometry/ray.h"
#include "core/geometry/rigid3.h"
#include "core/io/dataset.h"
#include "core/io/image.h"
#include "core/util/rng.h"
#include "core/volume/sampling.h"

namespace plantnerf::model {

// How a dataset becomes training data.
struct TrainingDataOptions {
  int downscale = 1;          // images (and cameras) are reduced by this integer factor (≥ 1)
  int holdout_every = 8;      // frame i is held out when i % holdout_every == 0 (0: none held out;
                              // with a single frame nothing is held out)
  int max_frames = 0;         // use at most this many frames, evenly spaced (0: all)
  double bounds_margin = 0.1; // the scene box is the dataset bounds grown by this fraction
  float background[3] = {0.0f, 0.0f, 0.0f};  // RGBA images are composited over this colour
  // Build the background image (BackgroundImage) from the training views' masks, and give every
  // ray the background colour of its pixel. Default false: one colour for every ray.
  bool background_image = false;

  // Checks downscale ≥ 1, holdout_every ≥ 0, max_frames ≥ 0, margin in [0, 2], background in [0,1].
  bool IsValid(std::string* error) const;
};

// One image with its camera.
struct TrainingView {
  std::string name;                // the frame name from the dataset
  Camera camera;                   // intrinsics of the (downscaled) image
  Rigid3 cam_from_world;           // pose
  bool heldout = false;            // not used for training
  std::vector<uint16_t> rgb;       // height × width × 3, value / 65535
  // Plant mask, height × width, 1 = plant (a block holding any plant pixel when downscaled);
  // empty: the frame has no mask.
  std::vector<uint8_t> mask;
  std::shared_ptr<const PixelDirectionTable> directions;  // per-pixel unit directions (camera)
  Eigen::Matrix3f world_from_cam_rotation = Eigen::Matrix3f::Identity();  // rotates directions
  Eigen::Vector3f center_in_world = Eigen::Vector3f::Zero();              // ray origin

  // Pixel colour channel c of (col, row) in [0, 1].
  float Color(int col, int row, int c) const {
    return rgb[(static_cast<size_t>(row) * camera.width + col) * 3 + c] * (1.0f / 65535.0f);
  }
};

// A batch of world rays with their target colours (flat arrays, 3 floats per ray).
struct RayBatch {
  std::vector<float> origins;     // n×3, world
  std::vector<float> directions;  // n×3, world, unit
  std::vector<float> rgb;         // n×3, targets in [0, 1]
  // n×3 colours behind the scene, one per ray (its pixel's in the background image); empty when
  // the data has no background image.
  std::vector<float> background;
  // Number of rays.
  int64_t size() const { return static_cast<int64_t>(origins.size() / 3); }
  // Sizes every array for n rays.
  void Resize(int64_t n) {
    origins.resize(3 * n);
    directions.resize(3 * n);
    rgb.resize(3 * n);
  }
};

// One input view for TrainingData::FromImages (tests and in-memory scenes).
struct ViewInput {
  std::string name;       // identifier
  Camera camera;          // must match the image size
  Rigid3 cam_from_world;  // pose
  Image image;            // RGB or RGBA (grey is replicated)
  // Plant mask at the image's size (1 = plant), or empty; used only when `downscale` is 1.
  std::vector<uint8_t> mask;
};

// The training data of one scene.
class TrainingData {
 public:
  // Loads every frame's image (downscaled) and builds the data. `bounds` of the dataset give the
  // scene box (ComputeSceneBounds when empty). Throws UserError for invalid options, unreadable
  // images, or when no training ray passes through the scene box.
  static TrainingData FromDataset(const Dataset& dataset, const TrainingDataOptions& options);
  // The same from images in memory (already at the resolution to train at; `downscale` applies).
  static TrainingData FromImages(std::vector<ViewInput> views, const AlignedBox& bounds_in_world,
                                 const TrainingDataOptions& options);

  // The cube the field's unit box covers.
  const SceneBox& scene_box() const { return box_; }
  // All views, in dataset order.
  const std::vector<TrainingView>& views() const { return views_; }
  // Indices of the training views and of the held-out views.
  const std::vector<int>& train_views() const { return train_views_; }
  const std::vector<int>& heldout_views() const { return heldout_views_; }
  // Number of training pixels (= rays).
  int64_t NumTrainRays() const { return train_pixel_offsets_.empty() ? 0 : train_pixel_offsets_.back(); }
  // Fraction of (a fixed sample of) training rays that pass through the scene box.
  double TrainRayHitFraction() const { return hit_fraction_; }
  // Mean colour value of the training pixels (0: all black).
  double MeanTrainColor() const { return mean_color_; }
  // Notes for the summary (e.g. "only one view: nothing held out"), one per line.
  const std::vector<std::string>& notes() const { return notes_; }

  // Draws n training rays with `rng`: round(n · plant_fraction) uniformly over the training
  // views' plant pixels (when any view has a mask with plant), the rest uniformly over all
  // training pixels. plant_fraction 0 draws exactly as a uniform sampler does.
  void SampleTrainBatch(int64_t n, Rng* rng, RayBatch* out, double plant_fraction = 0.0) const;
  // The background image: per pixel (all views share one image size), the median colour over the
  // training views whose mask says background there (the mask grown by 2 px), or the median of
  // all background pixels where fewer than 3 views see background. It holds what stays in place
  // in the frame (a backdrop, letterbox bands, vignetting) and is empty unless
  // options.background_image is set and at least 3 training views have masks with background.
  const std::vector<float>& BackgroundImage() const { return background_image_; }
  // Number of plant pixels of the training views (0: no masks).
  int64_t NumTrainPlantRays() const { return static_cast<int64_t>(train_plant_pixels_.size()); }
  // A fixed subset of up to n rays of the training (heldout = false) or held-out views, drawn
  // from `seed` (the same rays every call). Empty when there are no such views.
  void FixedRays(bool heldout, int64_t n, uint64_t seed, RayBatch* out) const;
  // Every pixel ray of view `view_index`, row-major.
  void ViewRays(int view_index, RayBatch* out) const;

  // The world ray through pixel (col, row) of view v.
  Ray PixelWorldRay(int view_index, int col, int row) const;

  // Median pixel footprint at the scene centre in unit-box units: distance from the camera to
  // the box centre / focal length / box edge. The capacity rule uses 1 / footprint as the
  // finest useful grid resolution.
  double MedianPixelFootprintInUnitBox() const { return pixel_footprint_; }
  // Largest image side in pixels.
  int MaxImageSide() const { return max_image_side_; }

 private:
  void Finish(const AlignedBox& bounds_in_world, const TrainingDataOptions& options);
  void FillRay(const TrainingView& view, int64_t pixel, RayBatch* out, int64_t slot) const;
  void BuildBackgroundImage();
  void SizeBatch(int64_t n, RayBatch* out) const;

  SceneBox box_;
  std::vector<TrainingView> views_;
  std::vector<int> train_views_;
  std::vector<int> heldout_views_;
  std::vector<int64_t> train_pixel_offsets_;  // prefix sums over train views (size + 1)
  std::vector<float> background_image_;       // height × width × 3, or empty
  std::vector<uint32_t> train_plant_pixels_;  // indices (as in train_pixel_offsets_) of plant pixels
  double hit_fraction_ = 0;
  double mean_color_ = 0;
  double pixel_footprint_ = 0;
  int max_image_side_ = 0;
  std::vector<std::string> notes_;
};

}  // namespace plantnerf::model
