// The coverage angle (view_coverage.h) on a hand-made field (tests/core/mesh/analytic_field.h):
// a "plant" ball at x = 0.4 and a "floater" ball at x = 0.78 on the same axis; training camera A
// looks along +x at the plant, camera B along −x through the floater. Checks the visibility test
// (a point behind the floater is not seen by B, a point on the ball's far side not by A), the
// angle to the nearest camera that sees a point, and the per-view means of FieldViewUncertainty.
#include "core/guidance/view_coverage.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/guidance/field_view_uncertainty.h"
#include "core/util/check.h"
#include "tests/core/mesh/analytic_field.h"
#include "tests/testing.h"

namespace plantnerf::guidance {
namespace {

const Eigen::Vector3d kPlant(0.4, 0.5, 0.5), kUp = Eigen::Vector3d::UnitZ();
const Eigen::Vector3d kA(-0.6, 0.5, 0.5), kB(1.6, 0.5, 0.5);

Camera TestCamera() { return Camera::Pinhole(64, 64, 80, 80, 32, 32); }

struct Scene {
  testing::AnalyticField field;
  model::ModelView view;
  std::vector<CoverageCamera> cameras;
  Scene() {
    view.field = &field;
    cameras.push_back({TestCamera(), LookAtCamFromWorld(kA, kPlant, kUp)});
    cameras.push_back({TestCamera(), LookAtCamFromWorld(kB, kPlant, kUp)});
  }
};

double AngleBetweenDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

TEST(ViewCoverage, DefaultOptionsAreValid) {
  std::string error;
  EXPECT_TRUE(CoverageOptions{}.IsValid(&error)) << error;
  CoverageOptions bad;
  bad.depth_map_size = 4;
  EXPECT_FALSE(bad.IsValid(&error));
  bad = {};
  bad.depth_tolerance = -0.1;
  EXPECT_FALSE(bad.IsValid(&error));
  Scene s;
  EXPECT_THROW(ViewCoverage(s.view, s.cameras, bad), UserError);
}

TEST(ViewCoverage, VisibilityAndAngleToTheNearestSeeingCamera) {
  Scene s;
  const ViewCoverage coverage(s.view, s.cameras, CoverageOptions{});
  ASSERT_EQ(coverage.NumCameras(), 2);
  const Eigen::Vector3d minus_x(-1, 0, 0), plus_x(1, 0, 0);
  // The plant's −x face from A itself: seen by A, 0°.
  EXPECT_LT(coverage.AngleDeg(kA, plus_x, 0.85), 1.0);
  // The floater's +x face from B itself: seen by B, 0°.
  EXPECT_LT(coverage.AngleDeg(kB, minus_x, 1.6 - 0.88), 1.0);
  // The plant's +x face (behind the floater from B, behind the plant from A): no camera sees it.
  // A test without visibility would answer 0° (B lies exactly on that ray).
  EXPECT_EQ(coverage.AngleDeg(kB, minus_x, 1.6 - 0.55), 180.0f);
  // A point on the plant facing −x−y, viewed from −y: only A sees it; the angle is the one at
  // the point between the view and A.
  const Eigen::Vector3d x = kPlant + 0.15 * Eigen::Vector3d(-1, -1, 0).normalized();
  const Eigen::Vector3d eye(0.4, -0.6, 0.5);
  const double expected = AngleBetweenDeg(eye - x, kA - x);
  EXPECT_NEAR(coverage.AngleDeg(eye, (x - eye).normalized(), (x - eye).norm()), expected, 0.5);
  EXPECT_GT(expected, 30.0);
}

TEST(ViewCoverage, ViewMeansAreSmallFromATrainingCameraAndLargeFromTheSide) {
  Scene s;
  const ViewCoverage coverage(s.view, s.cameras, CoverageOptions{});
  FieldViewOptions fo;
  fo.mc_passes = 2;
  const ViewUncertaintyFn render = FieldViewUncertainty(s.view, fo, nullptr, &coverage);
  const ViewUncertainty from_a = render(TestCamera(), LookAtCamFromWorld(kA, kPlant, kUp));
  EXPECT_GE(from_a.coverage_deg, 0.0);
  EXPECT_LT(from_a.coverage_deg, 2.0);
  EXPECT_LT(from_a.unseen_fraction, 0.02);
  // From +y, 90° from both cameras: every visible point is far from A and B, and the strip of
  // the plant between the floater's shadow and the far side is seen by neither.
  const ViewUncertainty from_side = render(TestCamera(), LookAtCamFromWorld(Eigen::Vector3d(0.55, 1.6, 0.5), kPlant, kUp));
  EXPECT_GT(from_side.coverage_deg, 45.0);
  EXPECT_GT(from_side.unseen_fraction, 0.01);
  // Without a ViewCoverage nothing is measured.
  EXPECT_LT(FieldViewUncertainty(s.view, fo)(TestCamera(), LookAtCamFromWorld(kA, kPlant, kUp)).coverage_deg, 0.0);
}

}  // namespace
}  // namespace plantnerf::guidance
