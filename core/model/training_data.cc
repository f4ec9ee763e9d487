#include "core/model/training_data.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>

#include <fmt/format.h>

#include "core/io/image_limits.h"
#include "core/io/mask_io.h"
#include "core/util/check.h"
#include "core/util/logging.h"

namespace plantnerf::model {

bool TrainingDataOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (downscale < 1) return fail(fmt::format("downscale must be ≥ 1 (got {})", downscale));
  if (holdout_every < 0) return fail(fmt::format("holdout_every must be ≥ 0 (got {})", holdout_every));
  if (max_frames < 0) return fail(fmt::format("max_frames must be ≥ 0 (got {})", max_frames));
  if (!(bounds_margin >= 0 && bounds_margin <= 2)) {
    return fail(fmt::format("bounds_margin must lie in [0, 2] (got {})", bounds_margin));
  }
  for (float c : background) {
    if (!(c >= 0 && c <= 1)) return fail(fmt::format("background must lie in [0, 1] (got {})", c));
  }
  return true;
}

namespace {

// `mask` (full resolution) at the training resolution: a block is plant when it holds any plant
// pixel, so 1-pixel stems survive a downscale. Empty (with a warning) when its size is not the
// image's: a mask of another frame must not decide which pixels are plant.
std::vector<uint8_t> DownscaledMask(const Mask& mask, int downscale, int width, int height,
                                    const std::filesystem::path& path) {
  if (ScaledSize(mask.width, 1.0 / downscale) != width || ScaledSize(mask.height, 1.0 / downscale) != height) {
    LogWarning("{}: mask is {}x{}, the image {}x{} at downscale {}; the mask is ignored", path.string(),
               mask.width, mask.height, width, height, downscale);
    return {};
  }
  std::vector<uint8_t> out(static_cast<size_t>(width) * height, 0);
  for (int y = 0; y < mask.height; ++y) {
    const int by = std::min(height - 1, static_cast<int>(int64_t{y} * height / mask.height));
    for (int x = 0; x < mask.width; ++x) {
      const int bx = std::min(width - 1, static_cast<int>(int64_t{x} * width / mask.width));
      if (mask.at(x, y)) out[static_cast<size_t>(by) * width + bx] = 1;
    }
  }
  return out;
}

void CheckOptions(const TrainingDataOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("training data options", error);
}

// Indices of `count` frames evenly spaced over [0, n).
std::vector<int> EvenlySpaced(int n, int count) {
  std::vector<int> out;
  if (count <= 0 || count >= n) {
    for (int i = 0; i < n; ++i) out.push_back(i);
    return out;
  }
  for (int k = 0; k < count; ++k) {
    out.push_back(static_cast<int>(std::floor((static_cast<double>(k) * n) / count)));
  }
  return out;
}

TrainingView MakeView(const std::string& name, const Camera& camera, const Rigid3& cam_from_world,
                      const Image& image, const float background[3], const std::string& where) {
  if (image.width != camera.width || image.height != camera.height) {
    throw UserError(where, "image size does not match its camera",
                    fmt::format("{}x{}", image.width, image.height),
                    fmt::format("{}x{}", camera.width, camera.height));
  }
  if (image.channels < 1) throw UserError(where, "image has no channels");
  TrainingView view;
  view.name = name;
  view.camera = camera;
  view.cam_from_world = cam_from_world;
  const size_t n = static_cast<size_t>(image.width) * image.height;
  view.rgb.resize(3 * n);
  for (size_t p = 0; p < n; ++p) {
    const float* px = &image.pixels[p * image.channels];
    const float alpha = image.channels == 4 ? std::clamp(px[3], 0.0f, 1.0f) : 1.0f;
    for (int c = 0; c < 3; ++c) {
      float v = image.channels >= 3 ? px[c] : px[0];
      if (!std::isfinite(v)) v = 0.0f;
      v = alpha * std::clamp(v, 0.0f, 1.0f) + (1.0f - alpha) * background[c];
      view.rgb[3 * p + c] = static_cast<uint16_t>(std::lround(v * 65535.0f));
    }
  }
  view.directions = CachedPixelDirections(camera);
  const Rigid3 world_from_cam = cam_from_world.Inverse();
  view.world_from_cam_rotation = world_from_cam.rotation.toRotationMatrix().cast<float>();
  view.center_in_world = CameraCenterInWorld(cam_from_world).cast<float>();
  return view;
}

// Smallest width or height of a training image after downscaling (--downscale 1000 made 1x1
// images and SSIM nan).
constexpr int kMinTrainingImageSide = 8;
// Estimated bytes per training pixel: 16-bit RGB (6) plus a share of the ray tables.
constexpr double kTrainingBytesPerPixel = 8;

// MemAvailable of /proc/meminfo in bytes (0: unknown).
double AvailableMemoryBytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  double kb = 0;
  std::string unit;
  while (in >> key >> kb >> unit) {
    if (key == "MemAvailable:") return kb * 1024.0;
  }
  return 0;
}

}  // namespace

TrainingData TrainingData::FromDataset(const Dataset& dataset, const TrainingDataOptions& options) {
  CheckOptions(options);
  if (dataset.frames.empty()) throw UserError(dataset.root.string(), "the dataset has no frames");
  TrainingData data;
  const std::vector<int> frames = EvenlySpaced(static_cast<int>(dataset.frames.size()),
                                               options.max_frames);
  // Before decoding anything: image headers against the pixel cap, the downscaled size against a
  // usable minimum, and the memory the float images will take against what the machine has.
  double bytes = 0;
  for (int f : frames) {
    const DatasetFrame& frame = dataset.frames[f];
    const ImageSize size = ReadImageSize(frame.image_path);
    CheckImagePixels(frame.image_path, size);
    const int w = ScaledSize(size.width, 1.0 / options.downscale);
    const int h = ScaledSize(size.height, 1.0 / options.downscale);
    if (w < kMinTrainingImageSide || h < kMinTrainingImageSide) {
      throw UserError(frame.image_path.string(),
                      fmt::format("downscale {} makes this {}x{} image {}x{}", options.downscale,
                                  size.width, size.height, w, h),
                      "", fmt::format("a downscale that leaves at least {} pixels per side",
                                      kMinTrainingImageSide));
    }
    bytes += static_cast<double>(w) * h * kTrainingBytesPerPixel;
  }
  const double available = AvailableMemoryBytes();
  if (available > 0 && bytes > available) {
    throw UserError(dataset.root.string(),
                    fmt::format("the {} frames need ~{:.1f} GB as training data, more than the "
                                "{:.1f} GB of memory available",
                                frames.size(), bytes * 1e-9, available * 1e-9),
                    "", "a larger --downscale or fewer frames (--max-frames)");
  }
  for (int f : frames) {
    const DatasetFrame& frame = dataset.frames[f];
    const Image image = LoadImage(frame.image_path, options.downscale);
    Camera camera = dataset.cameras.at(frame.camera_index);
    if (options.downscale > 1) camera = camera.Scaled(1.0 / options.downscale);
    data.views_.push_back(MakeView(frame.name, camera, frame.cam_from_world, image,
                                   options.background, frame.image_path.string()));
    if (!frame.mask_path.empty()) {
      data.views_.back().mask =
          DownscaledMask(LoadMaskFile(frame.mask_path, frame.mask_marks_background),
                         options.downscale, image.width, image.height, frame.mask_path);
    }
  }
  AlignedBox bounds = dataset.bounds;
  if (bounds.IsEmpty()) bounds = ComputeSceneBounds(dataset);
  data.Finish(bounds, options);
  return data;
}

TrainingData TrainingData::FromImages(std::vector<ViewInput> views,
                                      const AlignedBox& bounds_in_world,
                                      const TrainingDataOptions& options) {
  CheckOptions(options);
  if (views.empty()) throw UserError("training data", "no views given");
  TrainingData data;
  const std::vector<int> keep = EvenlySpaced(static_cast<int>(views.size()), options.max_frames);
  for (int i : keep) {
    ViewInput& v = views[i];
    Camera camera = v.camera;
    Image image = std::move(v.image);
    if (options.downscale > 1) {
      image = DownscaleImage(image, options.downscale);
      camera = camera.Scaled(1.0 / options.downscale);
    }
    data.views_.push_back(MakeView(v.name, camera, v.cam_from_world, image, options.background,
                                   "view " + v.name));
    if (options.downscale == 1 && v.mask.size() == static_cast<size_t>(image.width) * image.height) {
      data.views_.back().mask = std::move(v.mask);
    }
  }
  data.Finish(bounds_in_world, options);
  return data;
}

void TrainingData::Finish(const AlignedBox& bounds_in_world, const TrainingDataOptions& options) {
  if (bounds_in_world.IsEmpty() || !bounds_in_world.min.allFinite() ||
      !bounds_in_world.max.allFinite()) {
    throw UserError("scene bounds", "the scene bounds are empty or not finite", "",
                    "a box from the SfM points or the cameras' look-at region");
  }
  box_ = SceneBox::Containing(bounds_in_world.min.cast<float>(), bounds_in_world.max.cast<float>(),
                              static_cast<float>(options.bounds_margin));
  const int n = static_cast<int>(views_.size());
  for (int i = 0; i < n; ++i) {
    const bool heldout = n > 1 && options.holdout_every > 0 && i % options.holdout_every == 0;
    views_[i].heldout = heldout;
    (heldout ? heldout_views_ : train_views_).push_back(i);
  }
  if (n == 1) notes_.push_back("only one view: nothing is held out, no held-out PSNR");
  if (train_views_.empty()) {
    // holdout_every == 1 would hold out everything; train on all views instead.
    for (int i = 0; i < n; ++i) {
      views_[i].heldout = false;
      train_views_.push_back(i);
    }
    heldout_views_.clear();
    notes_.push_back("every view was held out: training on all views, no held-out PSNR");
  }
  train_pixel_offsets_.assign(1, 0);
  double color_sum = 0;
  for (int v : train_views_) {
    const TrainingView& view = views_[v];
    train_pixel_offsets_.push_back(train_pixel_offsets_.back() +
                                   static_cast<int64_t>(view.camera.width) * view.camera.height);
    for (uint16_t c : view.rgb) color_sum += c;
  }
  THROW_CHECK_LT(NumTrainRays(), int64_t{1} << 32);
  if (options.background_image) BuildBackgroundImage();
  train_plant_pixels_.clear();
  for (size_t k = 0; k < train_views_.size(); ++k) {
    const std::vector<uint8_t>& mask = views_[train_views_[k]].mask;
    for (size_t p = 0; p < mask.size(); ++p) {
      if (mask[p]) train_plant_pixels_.push_back(static_cast<uint32_t>(train_pixel_offsets_[k] + p));
    }
  }
  mean_color_ = color_sum / (65535.0 * 3.0 * static_cast<double>(NumTrainRays()));
  if (mean_color_ == 0.0) {
    notes_.push_back("all training images are black: the field can only learn empty space");
  }
  for (const auto& view : views_) {
    max_image_side_ = std::max({max_image_side_, view.camera.width, view.camera.height});
  }
  // Pixel footprint at the scene centre, in unit-box units.
  const Eigen::Vector3f center = box_.ToWorld(Eigen::Vector3f::Constant(0.5f));
  std::vector<double> footprints;
  for (int v : train_views_) {
    const TrainingView& view = views_[v];
    const double distance = (view.center_in_world - center).norm();
    footprints.push_back(distance / std::max(view.camera.fx, view.camera.fy) / box_.scale);
  }
  std::nth_element(footprints.begin(), footprints.begin() + footprints.size() / 2, footprints.end());
  pixel_footprint_ = footprints[footprints.size() / 2];
  // How many training rays pass through the box.
  RayBatch probe;
  FixedRays(false, 4096, 0x417ULL, &probe);
  const float lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
  int64_t hits = 0;
  for (int64_t r = 0; r < probe.size(); ++r) {
    const Eigen::Vector3f o = box_.ToUnit(Eigen::Map<const Eigen::Vector3f>(&probe.origins[3 * r]));
    float t0, t1;
    if (ClipRayToBox(o.data(), &probe.directions[3 * r], lo, hi, &t0, &t1) && t1 > t0) ++hits;
  }
  hit_fraction_ = probe.size() > 0 ? static_cast<double>(hits) / probe.size() : 0.0;
  if (hits == 0) {
    throw UserError("scene bounds",
                    "no training ray passes through the scene box (cameras look away from it)",
                    fmt::format("box min ({:.3g}, {:.3g}, {:.3g}) edge {:.3g}", box_.min_in_world.x(),
                                box_.min_in_world.y(), box_.min_in_world.z(), box_.scale),
                    "bounds that the cameras see");
  }
  if (hit_fraction_ < 0.5) {
    notes_.push_back(fmt::format(
        "only {:.0f} % of the training rays pass through the scene box; the others see the "
        "background colour",
        100.0 * hit_fraction_));
  }
  for (const auto& note : notes_) LogWarning("training data: {}", note);
}

void TrainingData::FillRay(const TrainingView& view, int64_t pixel, RayBatch* out,
                           int64_t slot) const {
  const int col = static_cast<int>(pixel % view.camera.width);
  const int row = static_cast<int>(pixel / view.camera.width);
  const Eigen::Vector3f d = view.world_from_cam_rotation * view.directions->at(col, row);
  for (int k = 0; k < 3; ++k) {
    out->origins[3 * slot + k] = view.center_in_world[k];
    out->directions[3 * slot + k] = d[k];
    out->rgb[3 * slot + k] = view.rgb[3 * pixel + k] * (1.0f / 65535.0f);
  }
  if (!background_image_.empty()) {
    for (int k = 0; k < 3; ++k) out->background[3 * slot + k] = background_image_[3 * pixel + k];
  }
}

void TrainingData::SampleTrainBatch(int64_t n, Rng* rng, RayBatch* out,
                                    double plant_fraction) const {
  SizeBatch(n, out);
  const uint32_t total = static_cast<uint32_t>(NumTrainRays());
  const uint32_t plant = static_cast<uint32_t>(train_plant_pixels_.size());
  const int64_t from_plant =
      plant == 0 ? 0 : std::llround(static_cast<double>(n) * std::clamp(plant_fraction, 0.0, 1.0));
  for (int64_t i = 0; i < n; ++i) {
    const int64_t idx = i < from_plant ? train_plant_pixels_[rng->UniformInt(plant)]
                                       : rng->UniformInt(total);
    const auto it = std::upper_bound(train_pixel_offsets_.begin(), train_pixel_offsets_.end(), idx);
    const size_t k = static_cast<size_t>(it - train_pixel_offsets_.begin()) - 1;
    FillRay(views_[train_views_[k]], idx - train_pixel_offsets_[k], out, i);
  }
}

void TrainingData::FixedRays(bool heldout, int64_t n, uint64_t seed, RayBatch* out) const {
  const std::vector<int>& ids = heldout ? heldout_views_ : train_views_;
  std::vector<int64_t> offsets = {0};
  for (int v : ids) {
    offsets.push_back(offsets.back() +
                      static_cast<int64_t>(views_[v].camera.width) * views_[v].camera.height);
  }
  const int64_t total = offsets.back();
  const int64_t count = std::min(n, total);
  SizeBatch(count, out);
  Rng rng(seed);
  for (int64_t i = 0; i < count; ++i) {
    // All pixels in order when there are few; otherwise a uniform draw.
    const int64_t idx = total <= n ? i : static_cast<int64_t>(rng.UniformInt(static_cast<uint32_t>(total)));
    const auto it = std::upper_bound(offsets.begin(), offsets.end(), idx);
    const size_t k = static_cast<size_t>(it - offsets.begin()) - 1;
    FillRay(views_[ids[k]], idx - offsets[k], out, i);
  }
}

void TrainingData::ViewRays(int view_index, RayBatch* out) const {
  const TrainingView& view = views_.at(view_index);
  const int64_t n = static_cast<int64_t>(view.camera.width) * view.camera.height;
  SizeBatch(n, out);
  for (int64_t p = 0; p < n; ++p) FillRay(view, p, out, p);
}

void TrainingData::SizeBatch(int64_t n, RayBatch* out) const {
  out->Resize(n);
  out->background.resize(background_image_.empty() ? 0 : static_cast<size_t>(3 * n));
}

void TrainingData::BuildBackgroundImage() {
  background_image_.clear();
  const int width = views_.front().camera.width, height = views_.front().camera.height;
  const size_t pixels = static_cast<size_t>(width) * height;
  std::vector<int> masked;
  for (int v : train_views_) {
    const TrainingView& view = views_[v];
    if (view.camera.width != width || view.camera.height != height) return;
    if (view.mask.size() == pixels) masked.push_back(v);
  }
  if (masked.size() < 3) return;
  // Background = outside the mask grown by 2 px (plant edges and thin stems stay out).
  std::vector<std::vector<uint8_t>> background(masked.size());
  int64_t any = 0;
  for (size_t k = 0; k < masked.size(); ++k) {
    const std::vector<uint8_t>& mask = views_[masked[k]].mask;
    std::vector<uint8_t>& bg = background[k];
    bg.assign(pixels, 1);
    for (int row = 0; row < height; ++row) {
      for (int col = 0; col < width; ++col) {
        if (!mask[static_cast<size_t>(row) * width + col]) continue;
        for (int dr = -2; dr <= 2; ++dr) {
          for (int dc = -2; dc <= 2; ++dc) {
            const int r = row + dr, c = col + dc;
            if (r >= 0 && r < height && c >= 0 && c < width) bg[static_cast<size_t>(r) * width + c] = 0;
          }
        }
      }
    }
    any += std::count(bg.begin(), bg.end(), uint8_t{1});
  }
  if (any == 0) return;
  // The fallback colour: the median of a sample of all background pixels.
  std::array<std::vector<uint16_t>, 3> sample;
  const size_t stride = std::max<size_t>(1, static_cast<size_t>(any) / 200000);
  size_t seen = 0;
  for (size_t k = 0; k < masked.size(); ++k) {
    for (size_t p = 0; p < pixels; ++p) {
      if (!background[k][p] || seen++ % stride != 0) continue;
      for (int c = 0; c < 3; ++c) sample[c].push_back(views_[masked[k]].rgb[3 * p + c]);
    }
  }
  float fallback[3];
  for (int c = 0; c < 3; ++c) {
    std::vector<uint16_t>& v = sample[c];
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    fallback[c] = v[v.size() / 2] * (1.0f / 65535.0f);
  }
  background_image_.resize(3 * pixels);
  std::vector<uint16_t> values;
  for (size_t p = 0; p < pixels; ++p) {
    for (int c = 0; c < 3; ++c) {
      values.clear();
      for (size_t k = 0; k < masked.size(); ++k) {
        if (background[k][p]) values.push_back(views_[masked[k]].rgb[3 * p + c]);
      }
      if (values.size() < 3) {
        background_image_[3 * p + c] = fallback[c];
        continue;
      }
      std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
      background_image_[3 * p + c] = values[values.size() / 2] * (1.0f / 65535.0f);
    }
  }
  LogInfo("training data: background image from the masked-out pixels of {} training views "
          "({}x{}, fallback {:.3f},{:.3f},{:.3f})",
          masked.size(), width, height, fallback[0], fallback[1], fallback[2]);
}

Ray TrainingData::PixelWorldRay(int view_index, int col, int row) const {
  const TrainingView& view = views_.at(view_index);
  Ray ray;
  ray.origin = view.center_in_world;
  ray.direction = view.world_from_cam_rotation * view.directions->at(col, row);
  return ray;
}

}  // namespace plantnerf::model
