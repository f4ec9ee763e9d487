#include "render/synth_render.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "core/util/check.h"
#include "core/util/rng.h"

namespace plantnerf::render {
namespace {
constexpr double kPi = 3.14159265358979323846;
}

bool SynthRenderOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!raster.IsValid(error)) return false;
  if (motion_blur_samples < 1 || motion_blur_samples > 64) return fail(fmt::format("motion_blur_samples must be in [1, 64] (got {})", motion_blur_samples));
  if (!(shutter >= 0 && shutter <= 1)) return fail(fmt::format("shutter must be in [0, 1] (got {})", shutter));
  if (!(exposure_variation >= 0 && exposure_variation < 0.5)) return fail(fmt::format("exposure_variation must be in [0, 0.5) (got {})", exposure_variation));
  if (!(noise_std >= 0 && noise_std < 0.5)) return fail(fmt::format("noise_std must be in [0, 0.5) (got {})", noise_std));
  if (!(shot_noise >= 0 && shot_noise < 0.1)) return fail(fmt::format("shot_noise must be in [0, 0.1) (got {})", shot_noise));
  return true;
}

Eigen::Vector2d SubFrameJitter(int s, int k) {
  if (k <= 1) return Eigen::Vector2d::Zero();
  if (k == 4) {
    static const double kRotatedGrid[4][2] = {{-0.375, -0.125}, {0.125, -0.375}, {0.375, 0.125}, {-0.125, 0.375}};
    return {kRotatedGrid[s][0], kRotatedGrid[s][1]};
  }
  double radical = 0, f = 0.5;
  for (unsigned i = static_cast<unsigned>(s) + 1; i > 0; i >>= 1, f *= 0.5) {
    if (i & 1) radical += f;
  }
  return {(s + 0.5) / k - 0.5, radical - 0.5};
}

SynthRenderer::SynthRenderer(Context* context, const synth::SynthPlant& plant,
                             const synth::HandheldTrajectory& trajectory, const SynthRenderOptions& options)
    : trajectory_(trajectory), options_(options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("synth render options", error);
  const Camera& camera = trajectory.camera();
  rasterizer_ = std::make_unique<MeshRasterizer>(context, camera.width, camera.height, options.raster);
  rasterizer_->SetMesh(plant.mesh);
  if (!plant.texture.rgb.empty()) {
    rasterizer_->SetTexture(plant.texture.width, plant.texture.height, plant.texture.rgb.data());
  }
  Rng rng(DeriveSeed(options.seed, 0xe7905e));
  for (double& p : exposure_phase_) p = rng.Uniform(0, 2 * kPi);
  if (options.noise_std > 0 || options.shot_noise > 0) {
    noise_table_.resize(kNoiseMask + 1);
    for (float& z : noise_table_) z = static_cast<float>(rng.Normal());
  }
}

double SynthRenderer::ExposureAt(int index) const {
  const double t = trajectory_.FrameTime(index);
  const double d = std::max(trajectory_.Duration(), 1e-6);
  const double wave = 0.5 * std::sin(2 * kPi * 1.3 * t / d + exposure_phase_[0]) +
                      0.3 * std::sin(2 * kPi * 3.1 * t / d + exposure_phase_[1]) +
                      0.2 * std::sin(2 * kPi * 0.4 * t + exposure_phase_[2]);
  return 1.0 + options_.exposure_variation * wave;
}

SynthFrame SynthRenderer::RenderFrame(int index, bool with_labels_depth, bool with_coverage) {
  THROW_CHECK(index >= 0 && index < trajectory_.num_frames());
  const Camera& camera = trajectory_.camera();
  SynthFrame frame;
  frame.width = camera.width;
  frame.height = camera.height;
  const size_t n = static_cast<size_t>(camera.width) * camera.height * 3;
  const int k = options_.motion_blur_samples;
  const double t0 = trajectory_.FrameTime(index);
  const double frame_dt = trajectory_.FrameTime(1) - trajectory_.FrameTime(0);  // 1 / fps
  accumulator_.assign(n, 0);
  std::vector<uint16_t> plant_count;  // sub-frames in which each pixel sees the plant
  if (with_coverage) plant_count.assign(n / 3, 0);
  for (int s = 0; s < k; ++s) {
    // Sub-frame times centred on the frame time, spread over the shutter interval.
    const double offset = k > 1 ? (static_cast<double>(s) / (k - 1) - 0.5) * options_.shutter * frame_dt : 0.0;
    const Rigid3 cam_from_world = trajectory_.CamFromWorldAt(t0 + offset);
    Camera jittered = camera;
    if (options_.jitter_antialias) {
      const Eigen::Vector2d d = SubFrameJitter(s, k);
      jittered.cx += d.x();
      jittered.cy += d.y();
    }
    rasterizer_->RenderColor(jittered, cam_from_world, &sub_frame_);
    for (size_t i = 0; i < n; ++i) accumulator_[i] = static_cast<uint16_t>(accumulator_[i] + sub_frame_[i]);
    if (with_coverage) {
      std::vector<uint8_t> sub_labels;
      rasterizer_->RenderLabelsDepth(jittered, cam_from_world, &sub_labels, nullptr);
      for (size_t i = 0; i < plant_count.size(); ++i) plant_count[i] += sub_labels[i] != 0;
    }
  }
  if (with_coverage) {
    frame.coverage.resize(plant_count.size());
    for (size_t i = 0; i < plant_count.size(); ++i) {
      frame.coverage[i] = static_cast<uint8_t>(std::lround(255.0 * plant_count[i] / k));
    }
  }
  frame.exposure = ExposureAt(index);
  // Exposure and noise, in 1/255 units. Noise: a per-frame random window (sequential, cache
  // friendly) into a fixed table of 4M standard normals made once from the seed, scaled by a
  // per-intensity sigma table (read noise + shot noise). Fast and deterministic.
  const double gain = frame.exposure / k;
  frame.rgb.resize(n);
  const bool noisy = options_.noise_std > 0 || options_.shot_noise > 0;
  if (!noisy) {
    for (size_t i = 0; i < n; ++i) {
      frame.rgb[i] = static_cast<uint8_t>(std::clamp(std::lround(accumulator_[i] * gain), 0L, 255L));
    }
  } else {
    Rng rng(DeriveSeed(options_.seed, static_cast<uint64_t>(index) + 1));
    const uint32_t offset = rng.NextU32() & kNoiseMask;
    const double read_var = std::pow(options_.noise_std * 255.0, 2);
    const double shot = options_.shot_noise * 255.0;
    float sigma[256];
    for (int v = 0; v < 256; ++v) sigma[v] = static_cast<float>(std::sqrt(read_var + shot * v));
    uint32_t j = offset;
    for (size_t i = 0; i < n; ++i) {
      const float v = static_cast<float>(accumulator_[i] * gain);
      const int level = std::clamp(static_cast<int>(v), 0, 255);
      const float noisy_v = v + sigma[level] * noise_table_[j];
      j = (j + 1) & kNoiseMask;
      frame.rgb[i] = static_cast<uint8_t>(std::clamp(static_cast<int>(std::lround(noisy_v)), 0, 255));
    }
  }
  if (with_labels_depth) {
    rasterizer_->RenderLabelsDepth(camera, trajectory_.CamFromWorld(index), &frame.labels, &frame.depth);
  }
  return frame;
}

std::vector<uint8_t> RenderContactSheet(Context* context, const std::vector<synth::SynthPlant>& plants,
                                        int tile_width, int tile_height, const RasterOptions& raster,
                                        int* sheet_width, int* sheet_height) {
  THROW_CHECK(!plants.empty());
  const int w = tile_width * static_cast<int>(plants.size());
  const int h = tile_height;
  cv::Mat sheet(h, w, CV_8UC3);
  MeshRasterizer rasterizer(context, tile_width, tile_height, raster);
  for (size_t p = 0; p < plants.size(); ++p) {
    const auto& plant = plants[p];
    rasterizer.SetMesh(plant.mesh);
    if (!plant.texture.rgb.empty()) rasterizer.SetTexture(plant.texture.width, plant.texture.height, plant.texture.rgb.data());
    const auto box = plant.mesh.BoundingBox();
    const Eigen::Vector3d centre = box.center().cast<double>();
    const double radius = 0.5 * box.diagonal().norm();
    synth::TrajectoryOptions t;
    t.width = tile_width;
    t.height = tile_height;
    t.num_frames = 1;
    t.fill = 1.05;
    const synth::HandheldTrajectory framing(t, centre, radius);
    const Rigid3 cam_from_world = synth::LookAtCamFromWorld(centre, framing.orbit_radius(), 0.6, 0.45);
    std::vector<uint8_t> rgb;
    rasterizer.RenderColor(framing.camera(), cam_from_world, &rgb);
    cv::Mat tile(tile_height, tile_width, CV_8UC3, rgb.data());
    cv::putText(tile, plant.traits.species, cv::Point(8, 22), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                cv::Scalar(40, 40, 40), 1, cv::LINE_AA);
    tile.copyTo(sheet(cv::Rect(static_cast<int>(p) * tile_width, 0, tile_width, tile_height)));
  }
  *sheet_width = w;
  *sheet_height = h;
  return std::vector<uint8_t>(sheet.data, sheet.data + static_cast<size_t>(w) * h * 3);
}

}  // namespace plantnerf::render
