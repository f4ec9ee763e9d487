#include "core/guidance/guidance.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/util/check.h"

namespace plantnerf::guidance {
namespace {

constexpr double kDeg = M_PI / 180.0;

void BinAxes(const Eigen::Vector3d& up, Eigen::Vector3d* a, Eigen::Vector3d* b) {
  Eigen::Vector3d ref = Eigen::Vector3d::UnitX();
  if (std::abs(ref.dot(up)) > 0.9) ref = Eigen::Vector3d::UnitY();
  *a = (ref - up * up.dot(ref)).normalized();
  *b = up.cross(*a);
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

bool GuidanceOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (azimuth_bins < 3 || azimuth_bins > 360) return fail(fmt::format("azimuth_bins must be in [3, 360] (got {})", azimuth_bins));
  if (elevation_bins < 1 || elevation_bins > 90) return fail(fmt::format("elevation_bins must be in [1, 90] (got {})", elevation_bins));
  if (!(min_elevation_deg > -90 && max_elevation_deg < 90 && min_elevation_deg < max_elevation_deg)) {
    return fail(fmt::format("elevation range must satisfy -90 < min < max < 90 (got [{}, {}])", min_elevation_deg, max_elevation_deg));
  }
  if (image_size < 4 || image_size > 4096) return fail(fmt::format("image_size must be in [4, 4096] (got {})", image_size));
  if (!(horizontal_fov_deg > 10 && horizontal_fov_deg < 150)) return fail(fmt::format("horizontal_fov_deg must be in (10, 150) (got {})", horizontal_fov_deg));
  if (!(distance_scale > 0) || !std::isfinite(distance_scale)) return fail(fmt::format("distance_scale must be > 0 (got {})", distance_scale));
  if (!(epistemic_factor > 0) || !(aleatoric_factor > 0)) return fail("epistemic_factor and aleatoric_factor must be > 0");
  if (!(coverage_film_more_deg > 0 && coverage_film_more_deg < 180)) {
    return fail(fmt::format("coverage_film_more_deg must be in (0, 180) (got {})", coverage_film_more_deg));
  }
  if (top_k < 1) return fail(fmt::format("top_k must be >= 1 (got {})", top_k));
  return true;
}

std::string EpistemicScoreName(EpistemicScore score) {
  return score == EpistemicScore::kCoverage ? "coverage" : "mc";
}

EpistemicScore EpistemicScoreFromName(const std::string& name) {
  if (name == "coverage") return EpistemicScore::kCoverage;
  if (name == "mc") return EpistemicScore::kMcDropout;
  throw UserError("guidance ranking", "unknown epistemic score", name,
                  "'coverage' (coverage angle, default) or 'mc' (MC-Dropout U_ep)");
}

Eigen::Vector3d BinDirection(const Eigen::Vector3d& up, double azimuth_deg, double elevation_deg) {
  Eigen::Vector3d a, b;
  BinAxes(up, &a, &b);
  const double az = azimuth_deg * kDeg, el = elevation_deg * kDeg;
  return (std::cos(el) * (std::cos(az) * a + std::sin(az) * b) + std::sin(el) * up).normalized();
}

void DirectionAngles(const Eigen::Vector3d& up, const Eigen::Vector3d& direction, double* azimuth_deg,
                     double* elevation_deg) {
  Eigen::Vector3d a, b;
  BinAxes(up, &a, &b);
  const Eigen::Vector3d d = direction.normalized();
  double az = std::atan2(d.dot(b), d.dot(a)) / kDeg;
  if (az < 0) az += 360.0;
  if (az >= 360.0) az -= 360.0;
  *azimuth_deg = az;
  *elevation_deg = std::asin(std::clamp(d.dot(up), -1.0, 1.0)) / kDeg;
}

Rigid3 LookAtCamFromWorld(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                          const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();  // camera looks along +z
  Eigen::Vector3d x = z.cross(up);                        // image right (y is image down)
  if (x.norm() < 1e-9) x = z.unitOrthogonal();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d cam_from_world_rotation;
  cam_from_world_rotation.row(0) = x;
  cam_from_world_rotation.row(1) = y;
  cam_from_world_rotation.row(2) = z;
  const Eigen::Quaterniond q(cam_from_world_rotation);
  return Rigid3(q.normalized(), -(cam_from_world_rotation * eye));
}

Guidance ComputeGuidance(const GuidanceScene& scene, const GuidanceOptions& options,
                         const ViewUncertaintyFn& render) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("guidance options", error);
  THROW_CHECK(render != nullptr);
  const Eigen::Vector3d up = scene.up_in_world.normalized();
  Guidance g;
  double distance = 0.0;
  for (const auto& c : scene.training_centers_in_world) distance += (c - scene.plant_center_in_world).norm();
  if (!scene.training_centers_in_world.empty()) {
    distance /= static_cast<double>(scene.training_centers_in_world.size());
  } else {
    distance = 1.0;
  }
  g.distance = distance * options.distance_scale;
  const int A = options.azimuth_bins, E = options.elevation_bins;
  const double az_step = 360.0 / A;
  const double el_step = (options.max_elevation_deg - options.min_elevation_deg) / E;
  const double f = 0.5 * options.image_size / std::tan(0.5 * options.horizontal_fov_deg * kDeg);
  const Camera camera = Camera::Pinhole(options.image_size, options.image_size, f, f,
                                        0.5 * options.image_size, 0.5 * options.image_size);
  for (int j = 0; j < E; ++j) {
    for (int i = 0; i < A; ++i) {
      GuidanceBin bin;
      bin.azimuth_index = i;
      bin.elevation_index = j;
      bin.azimuth_deg = (i + 0.5) * az_step;
      bin.elevation_deg = options.min_elevation_deg + (j + 0.5) * el_step;
      bin.camera_center_in_world = scene.plant_center_in_world +
                                   g.distance * BinDirection(up, bin.azimuth_deg, bin.elevation_deg);
      bin.cam_from_world = LookAtCamFromWorld(bin.camera_center_in_world, scene.plant_center_in_world, up);
      g.bins.push_back(bin);
    }
  }
  for (const auto& c : scene.training_centers_in_world) {
    double az, el;
    DirectionAngles(up, c - scene.plant_center_in_world, &az, &el);
    const int i = std::min(A - 1, static_cast<int>(az / az_step));
    const int j = std::clamp(static_cast<int>(std::floor((el - options.min_elevation_deg) / el_step)), 0, E - 1);
    ++g.bins[i + A * j].training_cameras;
  }
  std::vector<double> ep, al, cov;
  bool coverage_measured = true;
  for (auto& bin : g.bins) {
    bin.uncertainty = render(camera, bin.cam_from_world);
    ep.push_back(bin.uncertainty.mean_u_ep);
    al.push_back(bin.uncertainty.mean_u_al);
    cov.push_back(bin.uncertainty.coverage_deg);
    coverage_measured = coverage_measured && bin.uncertainty.coverage_deg >= 0;
    g.empty_views += bin.uncertainty.plant_pixels == 0 ? 1 : 0;
  }
  g.median_u_ep = Median(ep);
  g.median_u_al = Median(al);
  if (coverage_measured) g.median_coverage_deg = Median(cov);
  const bool by_coverage = coverage_measured && options.rank_by == EpistemicScore::kCoverage;
  g.ranking_score = by_coverage ? "coverage_deg" : "u_ep";
  for (auto& bin : g.bins) bin.score = by_coverage ? bin.uncertainty.coverage_deg : bin.uncertainty.mean_u_ep;
  g.ranking.resize(g.bins.size());
  std::iota(g.ranking.begin(), g.ranking.end(), 0);
  std::stable_sort(g.ranking.begin(), g.ranking.end(), [&](int a, int b) {
    const GuidanceBin &x = g.bins[a], &y = g.bins[b];
    if (x.score != y.score) return x.score > y.score;
    return x.uncertainty.mean_u_ep > y.uncertainty.mean_u_ep;
  });
  for (size_t r = 0; r < g.ranking.size(); ++r) g.bins[g.ranking[r]].rank = static_cast<int>(r) + 1;
  for (auto& bin : g.bins) {
    bin.film_more = by_coverage ? bin.score > std::max(options.coverage_film_more_deg,
                                                       options.epistemic_factor * g.median_coverage_deg)
                                : bin.uncertainty.mean_u_ep > options.epistemic_factor * g.median_u_ep;
    bin.improve_light = bin.uncertainty.mean_u_al > options.aleatoric_factor * g.median_u_al;
    std::vector<std::string> parts;
    if (bin.film_more) {
      parts.push_back(by_coverage ? fmt::format("film more views from here (no camera saw this side: {:.0f}° "
                                                "from the nearest one that did)", bin.score)
                                  : std::string("film more views from here (high epistemic uncertainty)"));
    }
    if (bin.improve_light) parts.push_back("improve light / move slower (high aleatoric uncertainty)");
    bin.advice = parts.empty() ? "ok" : fmt::format("{}", fmt::join(parts, "; "));
  }
  const GuidanceBin& top = g.bins[g.ranking[0]];
  const std::string mc =
      g.median_u_ep > 0
          ? fmt::format("U_ep {:.3g}, {:.1f}× the median", top.uncertainty.mean_u_ep,
                        top.uncertainty.mean_u_ep / g.median_u_ep)
          : fmt::format("U_ep {:.3g}, median 0", top.uncertainty.mean_u_ep);
  g.message = fmt::format("guidance: {} bins ranked by {}; most epistemic uncertainty at azimuth {:.0f}°, "
                          "elevation {:.0f}° ({}{}), {} training cameras there",
                          g.bins.size(), by_coverage ? "coverage angle" : "MC-Dropout U_ep", top.azimuth_deg,
                          top.elevation_deg,
                          by_coverage ? fmt::format("coverage angle {:.0f}°, median {:.0f}°; ", top.score, g.median_coverage_deg) : "",
                          mc, top.training_cameras);
  if (g.empty_views > 0) {
    // Said aloud: an empty view has no uncertainty to rank, so its bin's score means nothing.
    g.message += fmt::format("; WARNING: {} of {} virtual views see no plant pixel (their bins are "
                             "not ranked by what they show)",
                             g.empty_views, g.bins.size());
  }
  return g;
}

Json Guidance::ToJson(const GuidanceScene& scene, const GuidanceOptions& options) const {
  auto vec = [](const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); };
  Json jbins = Json::array();
  for (const auto& b : bins) {
    jbins.push_back({{"azimuth_deg", b.azimuth_deg}, {"elevation_deg", b.elevation_deg},
                     {"azimuth_index", b.azimuth_index}, {"elevation_index", b.elevation_index},
                     {"camera_center_in_world", vec(b.camera_center_in_world)},
                     {"cam_from_world", {{"rotation_wxyz", {b.cam_from_world.rotation.w(), b.cam_from_world.rotation.x(),
                                                            b.cam_from_world.rotation.y(), b.cam_from_world.rotation.z()}},
                                         {"translation", vec(b.cam_from_world.translation)}}},
                     {"training_cameras", b.training_cameras}, {"u_ep", b.uncertainty.mean_u_ep},
                     {"u_al", b.uncertainty.mean_u_al}, {"coverage_deg", b.uncertainty.coverage_deg},
                     {"unseen_fraction", b.uncertainty.unseen_fraction},
                     {"plant_pixels", b.uncertainty.plant_pixels}, {"score", b.score},
                     {"rank", b.rank}, {"film_more", b.film_more},
                     {"improve_light", b.improve_light}, {"advice", b.advice}});
  }
  Json recommendations = Json::array();
  for (int r = 0; r < std::min<int>(options.top_k, ranking.size()); ++r) {
    const GuidanceBin& b = bins[ranking[r]];
    recommendations.push_back({{"rank", r + 1}, {"bin", ranking[r]}, {"azimuth_deg", b.azimuth_deg},
                               {"elevation_deg", b.elevation_deg},
                               {"camera_center_in_world", vec(b.camera_center_in_world)},
                               {"advice", b.advice}});
  }
  return {{"plant_center_in_world", vec(scene.plant_center_in_world)},
          {"up_in_world", vec(scene.up_in_world)},
          {"units", scene.units},
          {"frame", "azimuth 0 = world x projected on the horizontal plane (y if x is vertical), "
                    "counter-clockwise about up; elevation 0 = horizontal"},
          {"azimuth_bins", options.azimuth_bins}, {"elevation_bins", options.elevation_bins},
          {"elevation_range_deg", {options.min_elevation_deg, options.max_elevation_deg}},
          {"distance", distance}, {"median_u_ep", median_u_ep}, {"median_u_al", median_u_al},
          {"median_coverage_deg", median_coverage_deg}, {"ranking_score", ranking_score},
          {"empty_views", empty_views},
          {"coverage_film_more_deg", options.coverage_film_more_deg},
          {"recommendations", recommendations}, {"bins", jbins}, {"message", message}};
}

}  // namespace plantnerf::guidance
