// Guidance and the mesh filter on a REAL trained field (slow, ~1–3 min on 2 loaded cores): a
// synth rosette (core/synth) ray-cast from 27 cameras on two rings (elevations 15° and 35°) with a
// 90° azimuth gap (no camera in [90°, 180°)), fast preset, a short budget.
//  * Guidance (issue 7, acceptance 3): 12 azimuth bins in the training elevation band, rendered
//    through the plant-only occupancy component, ranked by the coverage angle (view_coverage.h).
//    Checked: the top-ranked bin lies inside the gap and says "film more views"; the gap bins
//    (and only they) have no training camera; every bin's U_ep / U_al is finite and > 0 and its
//    coverage angle in [0°, 180°]; the virtual views see the plant against background (no fog
//    fills them). The gap bins' ranks under the coverage angle, under MC-Dropout U_ep (the
//    paper's ranking, which does not single out the gap: docs/results.md, "Guidance") and under
//    the angle from the plant centre are printed.
//  * Mesh filter, q̂(0.1) from the model's own plant rays: the paper's rule removes nothing; the
//    half-width rule with τ at this field's 99th U_total percentile removes some high-U points and
//    keeps the plant (Chamfer to the GT mesh within 5 % of the unfiltered mesh's, ≥ 90 % of the
//    faces kept, < 3 % of the inside points removed).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <numeric>
#include <numbers>

#include <fmt/format.h>

#include "core/eval/point_metrics.h"
#include "core/guidance/field_view_uncertainty.h"
#include "core/guidance/guidance.h"
#include "core/guidance/plant_region.h"
#include "core/mesh/extract.h"
#include "core/synth/mesh_bvh.h"
#include "core/synth/plant.h"
#include "core/synth/raycast_render.h"
#include "core/train/presets.h"
#include "core/train/trainer.h"
#include "core/util/threads.h"
#include "tests/testing.h"

namespace plantnerf::guidance {
namespace {

// The plant seed and the gap's start azimuth: 3 and 90° (the test); PLANTNERF_GAP_SEED and
// PLANTNERF_GAP_START override them for the measurement over several trainings (docs/results.md).
int EnvInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::atoi(v) : fallback;
}
const double kGapLo = EnvInt("PLANTNERF_GAP_START", 90), kGapHi = kGapLo + 90.0;

bool InGap(double azimuth_deg) {
  const double a = std::fmod(azimuth_deg - kGapLo + 720.0, 360.0);
  return a < kGapHi - kGapLo;
}

struct TrainedPlant {
  synth::SynthPlant plant;
  std::unique_ptr<synth::MeshBvh> bvh;
  Eigen::Vector3d centre, up = Eigen::Vector3d::UnitZ();
  double distance = 0;
  GuidanceScene scene;
  std::unique_ptr<model::TrainingData> data;
  std::unique_ptr<train::Trainer> trainer;
  std::unique_ptr<ThreadPool> pool;
  std::vector<model::ViewInput> calibration_views;  // copies of a few training views (for q̂)
  std::vector<CoverageCamera> cameras;               // the training cameras
};

TrainedPlant* Shared() {
  static TrainedPlant* t = [] {
    auto* s = new TrainedPlant;
    synth::PlantOptions po;
    po.species = synth::Species::kRosette;
    po.seed = EnvInt("PLANTNERF_GAP_SEED", 3);
    po.texture_size = 128;
    s->plant = synth::GeneratePlant(po);
    s->bvh = std::make_unique<synth::MeshBvh>(s->plant.mesh);
    const synth::MeshBvh& bvh = *s->bvh;
    const Eigen::Vector3d lo = s->plant.traits.bbox_min, hi = s->plant.traits.bbox_max;
    s->centre = 0.5 * (lo + hi);
    const int size = 48;
    const double fov = 50.0 * std::numbers::pi / 180.0, f = 0.5 * size / std::tan(0.5 * fov);
    s->distance = 0.5 * (hi - lo).norm() / std::tan(0.5 * fov) / 0.9;
    const Camera camera = Camera::Pinhole(size, size, f, f, 0.5 * size, 0.5 * size);
    synth::RaycastOptions ro;
    ro.num_threads = 2;
    std::vector<model::ViewInput> views;
    s->scene.plant_center_in_world = s->centre;
    for (int i = 0; i < 36; ++i) {
      const double az = i * 10.0 + 5.0;
      if (InGap(az)) continue;
      const Eigen::Vector3d c = s->centre + s->distance * BinDirection(s->up, az, i % 2 ? 15.0 : 35.0);
      model::ViewInput in;
      in.name = fmt::format("v{}", i);
      in.camera = camera;
      in.cam_from_world = LookAtCamFromWorld(c, s->centre, s->up);
      const synth::RaycastImage img = synth::RaycastRender(s->plant, bvh, camera, in.cam_from_world, ro);
      in.image = Image(size, size, 3);
      for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x)
          for (int k = 0; k < 3; ++k) in.image.at(x, y, k) = img.rgb[3 * (y * size + x) + k];
      if (i % 8 == 0) s->calibration_views.push_back(in);
      s->cameras.push_back({in.camera, in.cam_from_world});
      views.push_back(std::move(in));
      s->scene.training_centers_in_world.push_back(c);
    }
    model::TrainingDataOptions data_options;
    data_options.holdout_every = 0;
    s->data = std::make_unique<model::TrainingData>(model::TrainingData::FromImages(
        views, AlignedBox(lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo)), data_options));
    Json preset = train::LoadPreset("fast");
    preset["occupancy"]["warmup_updates"] = 2;
    preset["training"]["occupancy_update_interval"] = 8;
    preset["training"]["mse_warmup_steps"] = 100;
    const Json config = train::ResolveRunConfig(
        preset, {{"iterations", 800}, {"threads", 2}, {"eval_interval", 0}, {"batch_rays", 1024},
                 {"time_budget_s", 150}, {"background", {1.0, 1.0, 1.0}}}, *s->data);
    s->trainer = std::make_unique<train::Trainer>(config, s->data.get());
    std::cout << s->trainer->Run().BriefReport() << "\n";
    s->pool = std::make_unique<ThreadPool>(2);
    s->trainer->field().SetThreadPool(s->pool.get());
    return s;
  }();
  return t;
}

// Mean squared colour error of the deterministic render of a view against the ray-cast truth.
double ViewMse(const TrainedPlant& t, const model::ModelView& view, const Camera& camera, const Rigid3& cam_from_world) {
  std::vector<float> o, d;
  AppendPixelRays(camera, cam_from_world, &o, &d);
  model::RenderResult r;
  model::RenderRays(view, o.data(), d.data(), camera.width * camera.height, DropoutMode::Off(), &r, t.pool.get());
  synth::RaycastOptions ro;
  ro.num_threads = 2;
  const synth::RaycastImage truth = synth::RaycastRender(t.plant, *t.bvh, camera, cam_from_world, ro);
  double e = 0;
  for (size_t i = 0; i < truth.rgb.size(); ++i) e += std::pow(r.rgb[i] - truth.rgb[i], 2) / truth.rgb.size();
  return e;
}

// Spearman rank correlation of two samples (Pearson correlation of their ranks; ties get the
// mean of their ranks).
double Spearman(const std::vector<double>& a, const std::vector<double>& b) {
  const auto ranks = [](const std::vector<double>& v) {
    std::vector<double> r(v.size());
    for (size_t i = 0; i < v.size(); ++i) {
      const double below = std::count_if(v.begin(), v.end(), [&](double w) { return w < v[i]; });
      const double equal = std::count(v.begin(), v.end(), v[i]);
      r[i] = below + 0.5 * (equal + 1);
    }
    return r;
  };
  const std::vector<double> ra = ranks(a), rb = ranks(b);
  const double n = a.size(), ma = std::accumulate(ra.begin(), ra.end(), 0.0) / n,
               mb = std::accumulate(rb.begin(), rb.end(), 0.0) / n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < ra.size(); ++i) {
    sab += (ra[i] - ma) * (rb[i] - mb);
    saa += (ra[i] - ma) * (ra[i] - ma);
    sbb += (rb[i] - mb) * (rb[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

// Rank (1 = highest) of every bin under `value`, highest first.
std::vector<int> Ranks(const std::vector<double>& value) {
  std::vector<int> order(value.size()), rank(value.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return value[a] > value[b]; });
  for (size_t r = 0; r < order.size(); ++r) rank[order[r]] = static_cast<int>(r) + 1;
  return rank;
}

TEST(PlantGapGuidance, CoverageRanksTheGapFirstOnATrainedPlant) {
  TrainedPlant& t = *Shared();
  const OccupancyGrid plant_grid = PlantOnlyGrid(*t.trainer->View().grid);
  model::ModelView view = t.trainer->View();
  view.grid = &plant_grid;
  GuidanceOptions options;
  options.azimuth_bins = 12;
  options.elevation_bins = 1;
  options.min_elevation_deg = 10;
  options.max_elevation_deg = 40;
  options.image_size = 32;
  FieldViewOptions fo;
  fo.mc_passes = 8;
  CoverageOptions co;
  co.depth_map_size = 48;
  const ViewCoverage coverage(view, t.cameras, co, t.pool.get());
  ASSERT_EQ(coverage.NumCameras(), static_cast<int>(t.cameras.size()));
  const Guidance g = ComputeGuidance(t.scene, options, FieldViewUncertainty(view, fo, t.pool.get(), &coverage));
  ASSERT_EQ(g.bins.size(), 12u);
  EXPECT_EQ(g.ranking_score, "coverage_deg");
  // The two other signals, for the record: MC-Dropout U_ep (the paper's ranking) and the angle
  // from the plant centre to the nearest training camera (no geometry, no visibility).
  std::vector<double> mc, centre, coverage_deg, mse;
  const Camera camera32 = Camera::Pinhole(32, 32, 34.3, 34.3, 16, 16);  // ComputeGuidance's camera
  for (const auto& b : g.bins) {
    mc.push_back(b.uncertainty.mean_u_ep);
    coverage_deg.push_back(b.uncertainty.coverage_deg);
    mse.push_back(ViewMse(t, view, camera32, b.cam_from_world));
    const Eigen::Vector3d d = (b.camera_center_in_world - t.centre).normalized();
    double best = -1;
    for (const auto& c : t.scene.training_centers_in_world) best = std::max(best, d.dot((c - t.centre).normalized()));
    centre.push_back(std::acos(std::min(1.0, best)) * 180.0 / std::numbers::pi);
  }
  const std::vector<int> mc_rank = Ranks(mc), centre_rank = Ranks(centre), mse_rank = Ranks(mse);
  std::string gap_ranks, gap_mc_ranks;
  for (size_t i = 0; i < g.bins.size(); ++i) {
    const GuidanceBin& b = g.bins[i];
    const bool in_gap = InGap(b.azimuth_deg);
    EXPECT_EQ(b.training_cameras == 0, in_gap) << b.azimuth_deg;
    EXPECT_TRUE(std::isfinite(b.uncertainty.mean_u_ep) && b.uncertainty.mean_u_ep > 0) << b.azimuth_deg;
    EXPECT_TRUE(std::isfinite(b.uncertainty.mean_u_al) && b.uncertainty.mean_u_al > 0) << b.azimuth_deg;
    EXPECT_TRUE(b.uncertainty.coverage_deg >= 0 && b.uncertainty.coverage_deg <= 180) << b.azimuth_deg;
    const ViewMaps maps = RenderUncertaintyMaps(view, camera32, b.cam_from_world, fo, t.pool.get());
    double opacity = 0;
    for (float o : maps.opacity) opacity += o / maps.opacity.size();
    EXPECT_LT(opacity, 0.5) << "azimuth " << b.azimuth_deg << ": the view is filled, not a plant on background";
    EXPECT_GT(opacity, 0.01) << "azimuth " << b.azimuth_deg << ": the plant is not in the view";
    if (in_gap) {
      gap_ranks += fmt::format(" {}", b.rank);
      gap_mc_ranks += fmt::format(" {}", mc_rank[i]);
    }
    std::cout << "azimuth " << b.azimuth_deg << ": rank " << b.rank << ", coverage " << b.uncertainty.coverage_deg
              << "° (unseen " << b.uncertainty.unseen_fraction << "), U_ep " << b.uncertainty.mean_u_ep
              << " (MC rank " << mc_rank[i] << "), centre angle " << centre[i] << "° (rank " << centre_rank[i]
              << "), MSE to truth " << mse[i] << " (rank " << mse_rank[i] << "), U_al " << b.uncertainty.mean_u_al << ", " << b.training_cameras << " training cameras, opacity "
              << opacity << (in_gap ? "  (gap)" : "") << "\n";
  }
  std::cout << "gap [" << kGapLo << "°, " << kGapHi << "°): coverage ranks" << gap_ranks << "; MC U_ep ranks"
            << gap_mc_ranks << "\n";
  // How well each signal orders the bins by the render's actual error against the truth.
  std::cout << "Spearman rank correlation with the MSE to truth: coverage " << Spearman(coverage_deg, mse)
            << ", MC U_ep " << Spearman(mc, mse) << ", centre angle " << Spearman(centre, mse) << "\n";
  // Issue 7, acceptance 3: the top-ranked bin lies inside the gap, and it is flagged.
  const GuidanceBin& top = g.bins[g.ranking[0]];
  EXPECT_TRUE(InGap(top.azimuth_deg)) << "top bin at azimuth " << top.azimuth_deg;
  EXPECT_TRUE(top.film_more) << top.advice;
  EXPECT_NE(top.advice.find("film more views"), std::string::npos);
}

TEST(PlantGapGuidance, FilterRemovesHighUncertaintyAndKeepsThePlant) {
  TrainedPlant& t = *Shared();
  const model::ModelView view = t.trainer->View();
  // q̂(0.1) of this model: the 90 % quantile of s = ‖c − ĉ‖ / sqrt(U_total + ε) over the plant
  // rays (opacity ≥ 0.5) of a few of its views (a stand-in for a calibration plant; the model is far from converged, so its
  // U_total and its q̂ are not those of a bench plant).
  std::vector<double> scores;
  FieldViewOptions fo;
  fo.mc_passes = 6;
  for (const auto& v : t.calibration_views) {
    const ViewMaps maps = RenderUncertaintyMaps(view, v.camera, v.cam_from_world, fo, t.pool.get());
    const int w = v.camera.width, h = v.camera.height;
    std::vector<float> o, d;
    AppendPixelRays(v.camera, v.cam_from_world, &o, &d);
    model::RenderResult rr;
    model::RenderRays(view, o.data(), d.data(), w * h, DropoutMode::Off(), &rr, t.pool.get());
    for (int p = 0; p < w * h; ++p) {
      if (maps.opacity[p] < 0.5f) continue;  // background rays: exact white, score 0
      double e = 0;
      for (int k = 0; k < 3; ++k) e += std::pow(rr.rgb[3 * p + k] - v.image.at(p % w, p / w, k), 2);
      scores.push_back(std::sqrt(e) / std::sqrt(maps.u_al[p] + maps.u_ep[p] + 1e-6));
    }
  }
  ASSERT_GT(scores.size(), 100u);
  std::sort(scores.begin(), scores.end());
  const double q_hat = scores[static_cast<size_t>(std::ceil(0.9 * (scores.size() + 1))) - 1];
  mesh::MeshOptions options;
  options.resolution = 128;
  options.mc_passes = 6;
  options.q_hat = q_hat;
  // The paper's rule compares U_total (≤ β_max + U_ep, well under 1) with 1.5·q̂ (> 1): nothing goes.
  options.filter_rule = mesh::FilterRule::kPaper;
  const mesh::MeshResult paper = mesh::ExtractMesh(t.trainer->field(), view.grid, view.box, options);
  std::cout << "q̂(0.1) = " << q_hat << "; paper rule: " << paper.summary.message << "\n";
  EXPECT_EQ(paper.summary.points_filtered, 0);
  // Half-width rule with τ at the 99th percentile of this field's U_total: this short-trained
  // field's U_al is high everywhere (≈ 0.15), so the default τ would cut real leaf; a τ that cuts
  // the top 1 % must take only high-U points and keep the plant.
  options.filter_rule = mesh::FilterRule::kHalfWidth;
  const double p99 = paper.summary.u_total_p99;
  ASSERT_GT(p99, paper.summary.u_total_p50);
  options.color_tolerance = options.filter_factor * q_hat * std::sqrt(p99 + options.epsilon);
  const mesh::MeshResult r = mesh::ExtractMesh(t.trainer->field(), view.grid, view.box, options);
  std::cout << "τ = " << options.color_tolerance << ": " << r.summary.message << "\n";
  ASSERT_GT(r.unfiltered.NumFaces(), 100u);
  EXPECT_GT(r.summary.points_filtered, 0);
  EXPECT_LT(r.summary.points_filtered, 0.03 * r.summary.points_inside);
  EXPECT_GT(r.filtered.NumFaces(), 0.9 * r.unfiltered.NumFaces());
  const auto gt = eval::SampleSurface(t.plant.mesh.vertices, t.plant.mesh.faces, 50000, 1);
  const auto chamfer = [&](const TriangleMesh& m) {
    return eval::ComparePointSets(eval::SampleSurface(m.vertices, m.faces, 50000, 2), gt).chamfer;
  };
  const double c_filtered = chamfer(r.filtered), c_unfiltered = chamfer(r.unfiltered);
  std::cout << "Chamfer to GT: filtered " << c_filtered << ", unfiltered " << c_unfiltered << "\n";
  EXPECT_LE(c_filtered, 1.05 * c_unfiltered);
}

}  // namespace
}  // namespace plantnerf::guidance
