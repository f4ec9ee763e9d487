#include "core/io/dataset_summary.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace plantnerf {

namespace {
Json Vec(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }
// Rounds values that are zero up to floating-point noise relative to the vector's size.
std::string VecText(const Eigen::Vector3d& v) {
  const double scale = std::max(1.0, v.cwiseAbs().maxCoeff());
  auto c = [&](double x) { return std::abs(x) < 1e-12 * scale ? 0.0 : x; };
  return fmt::format("({:.6g}, {:.6g}, {:.6g})", c(v.x()), c(v.y()), c(v.z()));
}
double Degrees(double rad) { return rad * 180.0 / M_PI; }
double FovY(const Camera& c) { return 2.0 * std::atan(c.height / (2.0 * c.fy)); }
}  // namespace

DatasetSummary SummarizeDataset(const Dataset& dataset) {
  DatasetSummary s;
  s.format = dataset.source_format;
  s.convention = dataset.convention;
  s.units = dataset.units.empty() ? "unknown" : dataset.units;
  s.layout = dataset.layout;
  s.layout_note = dataset.layout_note;
  s.pose_source = dataset.pose_source;
  s.units_source = dataset.units_source;
  s.bounds_source = dataset.bounds_source;
  s.root = dataset.root.string();
  s.num_frames = static_cast<int>(dataset.frames.size());
  s.num_points = static_cast<int>(dataset.points_in_world.size());
  s.cameras = dataset.cameras;
  s.frames_per_camera.assign(dataset.cameras.size(), 0);
  for (const auto& f : dataset.frames) {
    if (f.camera_index >= 0 && f.camera_index < static_cast<int>(s.frames_per_camera.size())) {
      ++s.frames_per_camera[f.camera_index];
    }
  }
  s.bounds = dataset.bounds;
  s.look_at = ComputeLookAt(dataset);
  const auto centres = dataset.CameraCentersInWorld();
  s.orbit = FitCircle3d(centres);
  if (centres.size() > 1) {
    double sum = 0;
    for (size_t i = 1; i < centres.size(); ++i) sum += (centres[i] - centres[i - 1]).norm();
    s.mean_center_spacing = sum / (centres.size() - 1);
  }
  return s;
}

Json DatasetSummaryJson(const DatasetSummary& s) {
  Json j;
  j["format"] = s.format;
  j["convention"] = s.convention;
  j["units"] = s.units;
  j["layout"] = s.layout;
  j["layout_note"] = s.layout_note;
  j["pose_source"] = s.pose_source;
  j["units_source"] = s.units_source;
  j["bounds_source"] = s.bounds_source;
  j["root"] = s.root;
  j["num_frames"] = s.num_frames;
  j["num_cameras"] = s.cameras.size();
  Json cams = Json::array();
  for (size_t i = 0; i < s.cameras.size(); ++i) {
    const Camera& c = s.cameras[i];
    cams.push_back({{"model", std::string(CameraModelName(c.model))},
                    {"width", c.width},
                    {"height", c.height},
                    {"fx", c.fx},
                    {"fy", c.fy},
                    {"cx", c.cx},
                    {"cy", c.cy},
                    {"k1", c.k1},
                    {"k2", c.k2},
                    {"p1", c.p1},
                    {"p2", c.p2},
                    {"has_distortion", c.HasDistortion()},
                    {"fov_x_deg", Degrees(c.FieldOfViewX())},
                    {"fov_y_deg", Degrees(FovY(c))},
                    {"num_frames", s.frames_per_camera[i]}});
  }
  j["cameras"] = cams;
  j["resolution"] = s.cameras.empty() ? "" : fmt::format("{}x{}", s.cameras[0].width, s.cameras[0].height);
  j["num_points"] = s.num_points;
  if (!s.bounds.IsEmpty()) {
    j["bounds"] = {{"min", Vec(s.bounds.min)}, {"max", Vec(s.bounds.max)}, {"size", Vec(s.bounds.Size())}};
  } else {
    j["bounds"] = nullptr;
  }
  j["look_at"] = {{"ok", s.look_at.ok},
                  {"point", Vec(s.look_at.point)},
                  {"mean_distance", s.look_at.mean_distance},
                  {"rms_axis_distance", s.look_at.rms_axis_distance},
                  {"max_axis_distance", s.look_at.max_axis_distance}};
  if (s.orbit) {
    j["orbit"] = {{"ok", true},
                  {"center", Vec(s.orbit->center)},
                  {"normal", Vec(s.orbit->normal)},
                  {"radius", s.orbit->radius},
                  {"rms_radial_residual", s.orbit->rms_radial_residual},
                  {"rms_plane_residual", s.orbit->rms_plane_residual}};
  } else {
    j["orbit"] = {{"ok", false}};
  }
  j["mean_center_spacing"] = s.mean_center_spacing;
  return j;
}

std::string DatasetSummaryText(const DatasetSummary& s) {
  std::string t;
  const std::string unit = s.units == "unknown" ? "" : " " + s.units;
  t += fmt::format("dataset:     {}\n", s.root);
  t += fmt::format("format:      {} ({})\n", s.format, s.convention);
  if (!s.layout.empty()) {
    t += fmt::format("layout:      {}{}\n", s.layout, s.layout_note.empty() ? "" : " (" + s.layout_note + ")");
  }
  if (!s.pose_source.empty()) t += fmt::format("poses:       {}\n", s.pose_source);
  t += fmt::format("units:       {}{}\n", s.units, s.units_source.empty() ? "" : " (" + s.units_source + ")");
  t += fmt::format("frames:      {}\n", s.num_frames);
  t += fmt::format("cameras:     {}\n", s.cameras.size());
  for (size_t i = 0; i < s.cameras.size(); ++i) {
    const Camera& c = s.cameras[i];
    t += fmt::format("  camera {}:  {} {}x{}  fx={:.6g} fy={:.6g} cx={:.6g} cy={:.6g}", i,
                     CameraModelName(c.model), c.width, c.height, c.fx, c.fy, c.cx, c.cy);
    if (c.model == CameraModel::kOpenCV) {
      t += fmt::format("  k1={:.6g} k2={:.6g} p1={:.6g} p2={:.6g}", c.k1, c.k2, c.p1, c.p2);
    }
    t += fmt::format("  (fov {:.1f}x{:.1f} deg, {} frames)\n", Degrees(c.FieldOfViewX()),
                     Degrees(FovY(c)), s.frames_per_camera[i]);
  }
  if (!s.cameras.empty()) {
    t += fmt::format("resolution:  {}x{}\n", s.cameras[0].width, s.cameras[0].height);
  }
  t += fmt::format("points:      {}\n", s.num_points);
  if (!s.bounds.IsEmpty()) {
    t += fmt::format("bounds:      min {} max {} size {}{}{}\n", VecText(s.bounds.min),
                     VecText(s.bounds.max), VecText(s.bounds.Size()), unit,
                     s.bounds_source.empty() ? "" : "; " + s.bounds_source);
  }
  if (s.look_at.ok) {
    t += fmt::format("look-at:     {}; mean camera distance {:.6g}{}; optical axes within rms {:.3g}, "
                     "max {:.3g}\n",
                     VecText(s.look_at.point), s.look_at.mean_distance, unit,
                     s.look_at.rms_axis_distance, s.look_at.max_axis_distance);
  } else {
    t += "look-at:     none (optical axes near parallel, or fewer than 2 frames)\n";
  }
  if (s.orbit) {
    t += fmt::format("orbit:       radius {:.6g}{} around {} (rms radial residual {:.3g}, off-plane "
                     "rms {:.3g})\n",
                     s.orbit->radius, unit, VecText(s.orbit->center), s.orbit->rms_radial_residual,
                     s.orbit->rms_plane_residual);
  }
  if (s.num_frames > 1) {
    t += fmt::format("spacing:     mean distance between consecutive cameras {:.6g}{}\n",
                     s.mean_center_spacing, unit);
  }
  return t;
}

}  // namespace plantnerf
