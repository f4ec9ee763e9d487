#include "core/synth/trajectory.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/util/check.h"
#include "tests/testing.h"

namespace plantnerf::synth {
namespace {

TEST(TrajectoryOptions, DefaultsAreValid) {
  std::string error;
  EXPECT_TRUE(TrajectoryOptions().IsValid(&error)) << error;
}

TEST(TrajectoryOptions, RejectsBadValues) {
  TrajectoryOptions o;
  o.num_frames = 0;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("num_frames"), std::string::npos);
  EXPECT_THROW(HandheldTrajectory(o, Eigen::Vector3d::Zero(), 1.0), UserError);
  EXPECT_THROW(HandheldTrajectory(TrajectoryOptions(), Eigen::Vector3d::Zero(), 0.0), UserError);
}

TEST(LookAt, TargetProjectsToImageCentreAndUpIsUp) {
  const Camera camera = Camera::Pinhole(640, 480, 500, 500, 320, 240);
  const Eigen::Vector3d target(0.1, -0.2, 0.3);
  const Rigid3 cam_from_world = LookAtCamFromWorld(target, 2.0, 0.7, 0.4);
  const Eigen::Vector3d t_in_cam = cam_from_world * target;
  EXPECT_NEAR(t_in_cam.z(), 2.0, 1e-9);
  const Eigen::Vector2d px = camera.Project(t_in_cam);
  EXPECT_NEAR(px.x(), 320, 1e-6);
  EXPECT_NEAR(px.y(), 240, 1e-6);
  // A point above the target appears higher in the image (smaller v, OpenCV y down).
  EXPECT_LT(camera.Project(cam_from_world * (target + Eigen::Vector3d(0, 0, 0.1))).y(), 240);
}

TEST(HandheldTrajectory, OrbitsLooksAtTheTargetAndHasPausesAndSpeedChanges) {
  TrajectoryOptions o;
  o.seed = testing::kTestSeed;
  const Eigen::Vector3d target(0, 0, 0.1);
  const HandheldTrajectory traj(o, target, 0.15);
  ASSERT_EQ(traj.num_frames(), 300);
  const auto cams = traj.AllCamFromWorld();
  std::vector<double> step;
  for (int i = 0; i < traj.num_frames(); ++i) {
    const Eigen::Vector3d x = cams[i] * target;
    ASSERT_GT(x.z(), 0);
    const Eigen::Vector2d px = traj.camera().Project(x);
    // Hand shake moves the target a little off-centre, never out of the frame.
    EXPECT_LT(std::abs(px.x() - 320), 40);
    EXPECT_LT(std::abs(px.y() - 240), 40);
    EXPECT_NEAR(x.norm(), traj.orbit_radius(), 0.1 * traj.orbit_radius());
    if (i > 0) {
      step.push_back((CameraCenterInWorld(cams[i]) - CameraCenterInWorld(cams[i - 1])).norm());
    }
  }
  // One full turn.
  EXPECT_NEAR(traj.AzimuthAt(traj.Duration()) - traj.AzimuthAt(0), 2 * 3.14159265358979, 1e-9);
  std::sort(step.begin(), step.end());
  const double median = step[step.size() / 2];
  EXPECT_LT(step[5], 0.25 * median) << "pauses: some steps nearly still";
  EXPECT_GT(step[step.size() - 5], 1.4 * median) << "speed changes";
  // Elevation wobbles.
  double min_el = 90, max_el = -90;
  for (const auto& c : cams) {
    const Eigen::Vector3d d = CameraCenterInWorld(c) - target;
    const double el = std::asin(d.z() / d.norm()) * 180 / 3.14159265;
    min_el = std::min(min_el, el);
    max_el = std::max(max_el, el);
  }
  EXPECT_GT(max_el - min_el, 4.0);
  EXPECT_LT(max_el - min_el, 2 * o.elevation_wobble_deg + 4.0);
}

TEST(HandheldTrajectory, IsContinuousAndSeeded) {
  TrajectoryOptions o;
  const HandheldTrajectory a(o, Eigen::Vector3d::Zero(), 1.0), b(o, Eigen::Vector3d::Zero(), 1.0);
  const Rigid3 p = a.CamFromWorldAt(1.2345), q = a.CamFromWorldAt(1.2345 + 1e-4);
  EXPECT_LT((p.translation - q.translation).norm(), 1e-2 * a.orbit_radius());
  EXPECT_LT(RotationAngleBetween(p, q), 1e-3);
  EXPECT_EQ(a.CamFromWorld(17).translation, b.CamFromWorld(17).translation);
  o.seed = 2;
  const HandheldTrajectory c(o, Eigen::Vector3d::Zero(), 1.0);
  EXPECT_NE(a.CamFromWorld(17).translation, c.CamFromWorld(17).translation);
}

}  // namespace
}  // namespace plantnerf::synth
