// A hand-held camera trajectory around a plant: an approximately circular orbit with elevation
// wobble, smooth positional and rotational jitter, speed changes and pauses. The trajectory is a
// continuous function of time, so motion blur can sample it between frames.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"

namespace plantnerf::synth {

// Options of HandheldTrajectory.
struct TrajectoryOptions {
  int num_frames = 300;               // T frames (≥ 1)
  double fps = 30.0;                  // frames per second (> 0)
  double turns = 1.0;                 // orbits around the plant over the whole video (> 0)
  double elevation_deg = 25.0;        // mean camera elevation above the target's horizontal plane
  double elevation_wobble_deg = 8.0;  // amplitude of the slow elevation wobble (≥ 0)
  double radius_wobble = 0.05;        // relative amplitude of the orbit-radius variation (≥ 0, < 0.5)
  double jitter_position = 0.006;     // hand shake: positional jitter, relative to the radius (≥ 0)
  double jitter_rotation_deg = 0.6;   // hand shake: rotational jitter (≥ 0)
  double speed_variation = 0.5;       // relative amplitude of orbit-speed changes (≥ 0, < 1)
  int pauses = 2;                     // number of pauses where the camera (almost) stops (≥ 0)
  double pause_fraction = 0.06;       // each pause lasts this fraction of the video (≥ 0)
  double horizontal_fov_deg = 50.0;   // pinhole camera's horizontal field of view (in (10, 150))
  int width = 640;                    // image width in pixels (≥ 8)
  int height = 480;                   // image height in pixels (≥ 8)
  double fill = 0.8;                  // the target sphere spans this fraction of the shorter image side
  uint64_t seed = 1;                  // random seed of the wobble, jitter and pauses

  // True when every field is in range; otherwise writes the reason to *error.
  bool IsValid(std::string* error) const;
};

// The camera path. Construct it for a target (the plant's bounding sphere).
class HandheldTrajectory {
 public:
  // `target` is the point the camera looks at; `target_radius` (> 0) the radius of the sphere
  // around it that should fit the view (the orbit radius follows from fill and the fov).
  // Throws UserError when options are invalid.
  HandheldTrajectory(const TrajectoryOptions& options, const Eigen::Vector3d& target,
                     double target_radius);

  // The (pinhole, undistorted) camera shared by all frames.
  const Camera& camera() const { return camera_; }
  // Number of frames.
  int num_frames() const { return options_.num_frames; }
  // Time of frame i in seconds: i / fps.
  double FrameTime(int i) const { return i / options_.fps; }
  // Duration of the video in seconds.
  double Duration() const { return options_.num_frames / options_.fps; }
  // Mean orbit radius, in world units.
  double orbit_radius() const { return radius_; }

  // cam_from_world at time t (seconds; clamped to [0, Duration()]).
  Rigid3 CamFromWorldAt(double t) const;
  // cam_from_world of frame i.
  Rigid3 CamFromWorld(int i) const { return CamFromWorldAt(FrameTime(i)); }
  // All frames' cam_from_world.
  std::vector<Rigid3> AllCamFromWorld() const;
  // Orbit angle (radians, monotone) at time t: the speed profile with pauses.
  double AzimuthAt(double t) const;

 private:
  // Smooth band-limited noise in [-1, 1] (sum of sinusoids with random phases), channel c.
  double Noise(int channel, double t) const;

  TrajectoryOptions options_;
  Eigen::Vector3d target_;
  double radius_ = 1.0;
  Camera camera_;
  std::vector<double> azimuth_table_;  // azimuth at fine time steps
  double table_dt_ = 0.0;
  std::vector<double> phases_;         // noise phases, per channel and harmonic
  std::vector<double> frequencies_;
};

// A camera `distance` from `target` at the given azimuth/elevation (radians) looking at it,
// world z up, image x to the right (OpenCV axes). Used for contact sheets and test views.
Rigid3 LookAtCamFromWorld(const Eigen::Vector3d& target, double distance, double azimuth,
                          double elevation);
// cam_from_world of a camera at `eye` looking at `target` with world `up` pointing up in the image.
Rigid3 LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
              const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

}  // namespace plantnerf::synth
