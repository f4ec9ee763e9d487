// Re-capture guidance (issue 7, acceptance 3) with a stub view-uncertainty function: a synth
// orbit with a 90° azimuth gap → the top-ranked bin lies inside the gap. Also the bin geometry
// (virtual cameras look at the plant, image up = world up), advice, guidance.json, the picture;
// and the coverage ranking with a stub whose U_ep misleads (the gap still comes first; the
// paper's U_ep ranking does not; a bin without a coverage measurement falls back to U_ep).
#include "core/guidance/guidance.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/guidance/guidance_map.h"
#include "core/guidance/region_uncertainty.h"
#include "core/synth/trajectory.h"
#include "core/util/check.h"
#include "tests/testing.h"

namespace plantnerf::guidance {
namespace {

// Training cameras of a synth hand-held orbit around a plant at `centre`, with the frames whose
// azimuth (bin frame) lies in [gap_lo, gap_hi) removed.
std::vector<Eigen::Vector3d> OrbitWithGap(const Eigen::Vector3d& centre, double gap_lo, double gap_hi) {
  synth::TrajectoryOptions o;
  o.num_frames = 120;
  o.seed = testing::kTestSeed;
  const synth::HandheldTrajectory trajectory(o, centre, 0.15);
  std::vector<Eigen::Vector3d> centers;
  for (const Rigid3& cam_from_world : trajectory.AllCamFromWorld()) {
    const Eigen::Vector3d c = CameraCenterInWorld(cam_from_world);
    double az, el;
    DirectionAngles(Eigen::Vector3d::UnitZ(), c - centre, &az, &el);
    if (az >= gap_lo && az < gap_hi) continue;
    centers.push_back(c);
  }
  return centers;
}

// Stub: epistemic uncertainty grows with the angle to the nearest training camera (as seen from
// the plant centre); aleatoric is high for views from below the horizon.
ViewUncertaintyFn AngularStub(const GuidanceScene& scene) {
  return [scene](const Camera&, const Rigid3& cam_from_world) {
    const Eigen::Vector3d d = (CameraCenterInWorld(cam_from_world) - scene.plant_center_in_world).normalized();
    double best = -1.0;
    for (const auto& c : scene.training_centers_in_world) {
      best = std::max(best, d.dot((c - scene.plant_center_in_world).normalized()));
    }
    ViewUncertainty u;
    u.mean_u_ep = 0.01 + 0.1 * (1.0 - best);
    u.mean_u_al = d.dot(scene.up_in_world) < 0 ? 0.05 : 0.01;
    return u;
  };
}

TEST(Guidance, DefaultOptionsAreValid) {
  std::string error;
  EXPECT_TRUE(GuidanceOptions{}.IsValid(&error)) << error;
  GuidanceOptions bad;
  bad.azimuth_bins = 2;
  EXPECT_FALSE(bad.IsValid(&error));
  bad = {};
  bad.min_elevation_deg = 80;
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_THROW(ComputeGuidance({}, bad, AngularStub({})), UserError);
}

TEST(Guidance, AnglesRoundTripAndLookAtFramesThePlant) {
  const Eigen::Vector3d up = Eigen::Vector3d(0.1, -0.2, 1.0).normalized();
  for (double az : {5.0, 95.0, 200.0, 359.0}) {
    for (double el : {-30.0, 0.0, 45.0}) {
      double a, e;
      DirectionAngles(up, BinDirection(up, az, el), &a, &e);
      EXPECT_NEAR(a, az, 1e-9);
      EXPECT_NEAR(e, el, 1e-9);
    }
  }
  const Eigen::Vector3d target(0.3, -0.1, 0.2);
  const Eigen::Vector3d eye = target + 2.0 * BinDirection(up, 30, 20);
  const Rigid3 cam_from_world = LookAtCamFromWorld(eye, target, up);
  const Camera cam = Camera::Pinhole(64, 64, 60, 60, 32, 32);
  const Eigen::Vector2d px = cam.Project(cam_from_world * target);
  EXPECT_NEAR(px.x(), 32, 1e-6);
  EXPECT_NEAR(px.y(), 32, 1e-6);
  EXPECT_LT(cam.Project(cam_from_world * (target + 0.1 * up)).y(), 32.0);  // up is up in the image
  EXPECT_NEAR((CameraCenterInWorld(cam_from_world) - eye).norm(), 0.0, 1e-9);
}

TEST(Guidance, TopBinLiesInsideTheAzimuthGap) {
  GuidanceScene scene;
  scene.plant_center_in_world = Eigen::Vector3d(0.0, 0.0, 0.1);
  scene.training_centers_in_world = OrbitWithGap(scene.plant_center_in_world, 90.0, 180.0);
  ASSERT_GT(scene.training_centers_in_world.size(), 60u);
  GuidanceOptions options;
  const Guidance g = ComputeGuidance(scene, options, AngularStub(scene));
  ASSERT_EQ(g.bins.size(), 36u);
  const GuidanceBin& top = g.bins[g.ranking[0]];
  EXPECT_GT(top.azimuth_deg, 90.0);
  EXPECT_LT(top.azimuth_deg, 180.0);
  EXPECT_EQ(top.rank, 1);
  EXPECT_TRUE(top.film_more);
  EXPECT_EQ(top.training_cameras, 0);
  // Every bin in the gap has no training camera; the orbit elsewhere does.
  int covered = 0;
  for (const auto& b : g.bins) {
    if (b.azimuth_deg > 90 && b.azimuth_deg < 180) {
      EXPECT_EQ(b.training_cameras, 0);
    }
    covered += b.training_cameras;
  }
  EXPECT_EQ(covered, static_cast<int>(scene.training_centers_in_world.size()));
  // Below the horizon the stub is noisy: "improve light" there, not above.
  for (const auto& b : g.bins) EXPECT_EQ(b.improve_light, b.elevation_deg < 0) << b.elevation_deg;
  const Json j = g.ToJson(scene, options);
  EXPECT_EQ(j.at("bins").size(), 36u);
  EXPECT_EQ(j.at("recommendations").size(), 3u);
  EXPECT_EQ(j.at("recommendations")[0].at("rank"), 1);
  EXPECT_NE(j.at("recommendations")[0].at("advice").get<std::string>().find("film more views"), std::string::npos);
  EXPECT_NEAR(g.distance, (scene.training_centers_in_world[0] - scene.plant_center_in_world).norm(),
              0.2 * g.distance);
}

TEST(Guidance, PolarMapShowsBinsCamerasAndTopRank) {
  GuidanceScene scene;
  scene.training_centers_in_world = OrbitWithGap(Eigen::Vector3d::Zero(), 90.0, 180.0);
  GuidanceOptions options;
  const Guidance g = ComputeGuidance(scene, options, AngularStub(scene));
  const Rgb8Image img = DrawGuidanceMap(g, scene, options, 400);
  ASSERT_EQ(img.width, 800);
  ASSERT_EQ(img.height, 400);
  int red = 0, white_dots = 0;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < 400; ++x) {
      const Rgb8 c = img.at(x, y);
      red += c[0] > 200 && c[1] < 50 && c[2] < 50;
    }
  }
  EXPECT_GT(red, 50);
  // The pixel at the top bin's centre in the U_ep panel is the bright end of viridis (yellow).
  const GuidanceBin& top = g.bins[g.ranking[0]];
  const double el_step = (options.max_elevation_deg - options.min_elevation_deg) / options.elevation_bins;
  const double r = 400 * 0.38 * (options.max_elevation_deg - top.elevation_deg - 0.25 * el_step) /
                   (options.max_elevation_deg - options.min_elevation_deg);
  const Rgb8 c = img.at(static_cast<int>(200 + r * std::cos((top.azimuth_deg + 7) * M_PI / 180)),
                        static_cast<int>(210 - r * std::sin((top.azimuth_deg + 7) * M_PI / 180)));
  EXPECT_GT(c[0], 150);  // viridis high end ≈ (253, 231, 37)
  EXPECT_GT(c[1], 150);
  (void)white_dots;
  testing::TempDir dir;
  WriteGuidanceMap(dir / "guidance.png", g, scene, options);
  EXPECT_TRUE(std::filesystem::file_size(dir / "guidance.png") > 1000);
}

// Stub with a coverage angle (degrees to the nearest training camera, as seen from the plant
// centre) and a U_ep that is HIGHEST where the cameras are (as a misleading MC estimate can be).
ViewUncertaintyFn CoverageStub(const GuidanceScene& scene, bool measure_every_bin = true) {
  return [scene, measure_every_bin](const Camera&, const Rigid3& cam_from_world) {
    const Eigen::Vector3d d = (CameraCenterInWorld(cam_from_world) - scene.plant_center_in_world).normalized();
    double best = -1.0;
    for (const auto& c : scene.training_centers_in_world) {
      best = std::max(best, d.dot((c - scene.plant_center_in_world).normalized()));
    }
    ViewUncertainty u;
    u.mean_u_ep = 0.01 + 0.1 * best;
    u.mean_u_al = 0.01;
    u.coverage_deg = std::acos(std::clamp(best, -1.0, 1.0)) * 180.0 / M_PI;
    if (!measure_every_bin && d.z() < 0.17) u.coverage_deg = -1;  // the lowest bins (< 10°): not measured
    return u;
  };
}

TEST(Guidance, CoverageRankingFindsTheGapWhereUepDoesNot) {
  GuidanceScene scene;
  scene.plant_center_in_world = Eigen::Vector3d(0.0, 0.0, 0.1);
  scene.training_centers_in_world = OrbitWithGap(scene.plant_center_in_world, 90.0, 180.0);
  GuidanceOptions options;
  const Guidance g = ComputeGuidance(scene, options, CoverageStub(scene));
  EXPECT_EQ(g.ranking_score, "coverage_deg");
  const GuidanceBin& top = g.bins[g.ranking[0]];
  EXPECT_GT(top.azimuth_deg, 90.0);
  EXPECT_LT(top.azimuth_deg, 180.0);
  EXPECT_EQ(top.score, top.uncertainty.coverage_deg);
  EXPECT_TRUE(top.film_more);
  EXPECT_NE(top.advice.find("no camera saw this side"), std::string::npos) << top.advice;
  EXPECT_GT(g.median_coverage_deg, 0.0);
  // "Film more" needs both the absolute and the relative threshold.
  for (const auto& b : g.bins) {
    EXPECT_EQ(b.film_more, b.score > std::max(options.coverage_film_more_deg, 1.5 * g.median_coverage_deg)) << b.azimuth_deg;
  }
  const Json j = g.ToJson(scene, options);
  EXPECT_EQ(j.at("ranking_score"), "coverage_deg");
  EXPECT_EQ(j.at("bins")[g.ranking[0]].at("coverage_deg").get<double>(), top.uncertainty.coverage_deg);
  EXPECT_EQ(j.at("bins")[g.ranking[0]].at("u_ep").get<double>(), top.uncertainty.mean_u_ep);
  // Three panels (coverage, MC U_ep, U_al) when coverage is measured.
  EXPECT_EQ(DrawGuidanceMap(g, scene, options, 200).width, 600);
  // The paper's ranking on the same views puts a covered bin first.
  options.rank_by = EpistemicScore::kMcDropout;
  const Guidance mc = ComputeGuidance(scene, options, CoverageStub(scene));
  EXPECT_EQ(mc.ranking_score, "u_ep");
  EXPECT_GT(mc.bins[mc.ranking[0]].training_cameras, 0);
  // A bin without a coverage measurement: the ranking falls back to U_ep.
  options.rank_by = EpistemicScore::kCoverage;
  EXPECT_EQ(ComputeGuidance(scene, options, CoverageStub(scene, false)).ranking_score, "u_ep");
  EXPECT_EQ(EpistemicScoreFromName(EpistemicScoreName(EpistemicScore::kMcDropout)), EpistemicScore::kMcDropout);
  EXPECT_THROW(EpistemicScoreFromName("dropout"), UserError);
  options.coverage_film_more_deg = 180;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
}

TEST(RegionUncertainty, MeansPerRegionAndDominantComponent) {
  const std::vector<int> labels = {0, 1, 1, 5, 5, 3, -1};
  const std::vector<float> u_al = {9, 0.02f, 0.04f, 0.01f, 0.03f, 0.05f, 9};
  const std::vector<float> u_ep = {9, 0.01f, 0.01f, 0.10f, 0.20f, 0.01f, 9};
  RegionAccumulator acc;
  acc.Add(labels.data(), u_al.data(), u_ep.data(), labels.size());
  const auto rows = acc.Result(SynthRegionNames());
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].name, "leaf_surface");
  EXPECT_NEAR(rows[0].mean_u_al, 0.03, 1e-7);
  EXPECT_EQ(rows[0].dominant, "aleatoric");
  EXPECT_EQ(rows[2].name, "occluded");
  EXPECT_NEAR(rows[2].mean_u_ep, 0.15, 1e-7);
  EXPECT_NEAR(rows[2].epistemic_fraction, 0.15 / 0.17, 1e-6);
  EXPECT_EQ(rows[2].dominant, "epistemic");
  EXPECT_EQ(RegionTableToJson(rows).size(), 3u);
}

}  // namespace
}  // namespace plantnerf::guidance
