#include "core/synth/trajectory.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/util/check.h"
#include "core/util/rng.h"

namespace plantnerf::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kHarmonics = 4;
constexpr int kChannels = 8;  // 0 elevation, 1 radius, 2-4 position, 5-7 rotation
constexpr int kTableStepsPerFrame = 16;

double Deg(double d) { return d * kPi / 180.0; }

}  // namespace

bool TrajectoryOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (num_frames < 1) return fail(fmt::format("num_frames must be >= 1 (got {})", num_frames));
  if (!(fps > 0) || !std::isfinite(fps)) return fail(fmt::format("fps must be > 0 (got {})", fps));
  if (!(turns > 0) || !std::isfinite(turns)) return fail(fmt::format("turns must be > 0 (got {})", turns));
  if (!(std::abs(elevation_deg) < 89)) return fail(fmt::format("elevation_deg must be in (-89, 89) (got {})", elevation_deg));
  if (!(elevation_wobble_deg >= 0 && elevation_wobble_deg < 45)) return fail(fmt::format("elevation_wobble_deg must be in [0, 45) (got {})", elevation_wobble_deg));
  if (!(radius_wobble >= 0 && radius_wobble < 0.5)) return fail(fmt::format("radius_wobble must be in [0, 0.5) (got {})", radius_wobble));
  if (!(jitter_position >= 0 && jitter_position < 0.2)) return fail(fmt::format("jitter_position must be in [0, 0.2) (got {})", jitter_position));
  if (!(jitter_rotation_deg >= 0 && jitter_rotation_deg < 10)) return fail(fmt::format("jitter_rotation_deg must be in [0, 10) (got {})", jitter_rotation_deg));
  if (!(speed_variation >= 0 && speed_variation < 1)) return fail(fmt::format("speed_variation must be in [0, 1) (got {})", speed_variation));
  if (pauses < 0 || pauses > 20) return fail(fmt::format("pauses must be in [0, 20] (got {})", pauses));
  if (!(pause_fraction >= 0 && pause_fraction * pauses < 0.8)) return fail(fmt::format("pauses x pause_fraction must be < 0.8 (got {} x {})", pauses, pause_fraction));
  if (!(horizontal_fov_deg > 10 && horizontal_fov_deg < 150)) return fail(fmt::format("horizontal_fov_deg must be in (10, 150) (got {})", horizontal_fov_deg));
  if (width < 8 || height < 8 || width > 16384 || height > 16384) return fail(fmt::format("image size must be in [8, 16384] (got {}x{})", width, height));
  if (!(fill > 0.05 && fill <= 1.5)) return fail(fmt::format("fill must be in (0.05, 1.5] (got {})", fill));
  return true;
}

Rigid3 LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();          // camera forward
  Eigen::Vector3d x = z.cross(up);                                // camera right (y down)
  if (x.norm() < 1e-9) x = z.cross(Eigen::Vector3d::UnitY());
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);                           // camera down
  Eigen::Matrix3d world_from_cam_rotation;
  world_from_cam_rotation.col(0) = x;
  world_from_cam_rotation.col(1) = y;
  world_from_cam_rotation.col(2) = z;
  const Eigen::Matrix3d cam_from_world_rotation = world_from_cam_rotation.transpose();
  return Rigid3(Eigen::Quaterniond(cam_from_world_rotation), -cam_from_world_rotation * eye);
}

Rigid3 LookAtCamFromWorld(const Eigen::Vector3d& target, double distance, double azimuth,
                          double elevation) {
  const Eigen::Vector3d eye = target + distance * Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth),
                                                                  std::cos(elevation) * std::sin(azimuth),
                                                                  std::sin(elevation));
  return LookAt(eye, target);
}

HandheldTrajectory::HandheldTrajectory(const TrajectoryOptions& options, const Eigen::Vector3d& target,
                                       double target_radius)
    : options_(options), target_(target) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("trajectory options", error);
  if (!(target_radius > 0) || !std::isfinite(target_radius)) {
    throw UserError("trajectory target radius", "must be positive", fmt::format("{}", target_radius), "> 0");
  }
  const double fx = options.width / (2.0 * std::tan(Deg(options.horizontal_fov_deg) / 2.0));
  camera_ = Camera::Pinhole(options.width, options.height, fx, fx, options.width / 2.0, options.height / 2.0);
  // The sphere of radius r at distance D subtends 2·r·f/D pixels; make it `fill` of the short side.
  const double short_side = std::min(options.width, options.height);
  radius_ = 2.0 * target_radius * fx / (options.fill * short_side);

  Rng rng(DeriveSeed(options.seed, 0x7a11));
  for (int c = 0; c < kChannels; ++c) {
    for (int h = 0; h < kHarmonics; ++h) {
      phases_.push_back(rng.Uniform(0, 2 * kPi));
      // Slow channels (elevation, radius) cycle a few times per video; jitter at 0.5–3 Hz.
      const double base = c < 2 ? (1.0 + h) / std::max(Duration(), 1e-3) : 0.5 + 0.8 * h;
      frequencies_.push_back(base * rng.Uniform(0.8, 1.25));
    }
  }
  // Speed profile: 1 + variation · smooth noise, times pause dips; integrate to the azimuth.
  std::vector<double> pause_centres;
  for (int p = 0; p < options.pauses; ++p) {
    pause_centres.push_back((p + rng.Uniform(0.3, 0.7)) / options.pauses);
  }
  const double speed_phase = rng.Uniform(0, 2 * kPi);
  const int steps = options.num_frames * kTableStepsPerFrame;
  table_dt_ = Duration() / steps;
  azimuth_table_.assign(steps + 1, 0.0);
  const double start = rng.Uniform(0, 2 * kPi);
  std::vector<double> speed(steps + 1);
  for (int i = 0; i <= steps; ++i) {
    const double f = static_cast<double>(i) / steps;
    double s = 1.0 + options.speed_variation *
                         (0.6 * std::sin(2 * kPi * 1.5 * f + speed_phase) +
                          0.4 * std::sin(2 * kPi * 3.7 * f + 2.0 * speed_phase));
    for (double c : pause_centres) {
      const double d = std::abs(f - c) / std::max(options.pause_fraction * 0.5, 1e-9);
      if (d < 1.0) s *= 0.02;                      // held nearly still
      else if (d < 1.6) s *= 0.02 + 0.98 * (d - 1.0) / 0.6;  // slowing down / speeding up
    }
    speed[i] = std::max(s, 0.0);
  }
  double total = 0.0;
  for (int i = 1; i <= steps; ++i) {
    total += 0.5 * (speed[i] + speed[i - 1]);
    azimuth_table_[i] = total;
  }
  const double scale = total > 0 ? 2 * kPi * options.turns / total : 0.0;
  for (double& a : azimuth_table_) a = start + a * scale;
}

double HandheldTrajectory::Noise(int channel, double t) const {
  double sum = 0.0, norm = 0.0;
  for (int h = 0; h < kHarmonics; ++h) {
    const double w = 1.0 / (1.0 + h);
    sum += w * std::sin(2 * kPi * frequencies_[channel * kHarmonics + h] * t + phases_[channel * kHarmonics + h]);
    norm += w;
  }
  return sum / norm;
}

double HandheldTrajectory::AzimuthAt(double t) const {
  const double x = std::clamp(t, 0.0, Duration()) / table_dt_;
  const size_t i = std::min(static_cast<size_t>(x), azimuth_table_.size() - 2);
  const double f = x - i;
  return azimuth_table_[i] + f * (azimuth_table_[i + 1] - azimuth_table_[i]);
}

Rigid3 HandheldTrajectory::CamFromWorldAt(double t) const {
  t = std::clamp(t, 0.0, Duration());
  const double azimuth = AzimuthAt(t);
  const double elevation = Deg(options_.elevation_deg + options_.elevation_wobble_deg * Noise(0, t));
  const double radius = radius_ * (1.0 + options_.radius_wobble * Noise(1, t));
  Eigen::Vector3d eye = target_ + radius * Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth),
                                                           std::cos(elevation) * std::sin(azimuth),
                                                           std::sin(elevation));
  const double jp = options_.jitter_position * radius_;
  eye += jp * Eigen::Vector3d(Noise(2, t), Noise(3, t), Noise(4, t));
  const Rigid3 look = LookAt(eye, target_);
  const double jr = Deg(options_.jitter_rotation_deg);
  const Eigen::Quaterniond shake =
      Eigen::AngleAxisd(jr * Noise(5, t), Eigen::Vector3d::UnitX()) *
      Eigen::AngleAxisd(jr * Noise(6, t), Eigen::Vector3d::UnitY()) *
      Eigen::AngleAxisd(jr * Noise(7, t), Eigen::Vector3d::UnitZ());
  // Rotate the camera about its own centre: cam'_from_world = shake · cam_from_world.
  const Eigen::Quaterniond rotation = shake * look.rotation;
  return Rigid3(rotation, -(rotation * eye));
}

std::vector<Rigid3> HandheldTrajectory::AllCamFromWorld() const {
  std::vector<Rigid3> out;
  out.reserve(options_.num_frames);
  for (int i = 0; i < options_.num_frames; ++i) out.push_back(CamFromWorld(i));
  return out;
}

}  // namespace plantnerf::synth
