#include "core/mesh/extract.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "core/mesh/marching_cubes.h"
#include "core/util/check.h"
#include "core/util/logging.h"
#include "core/util/rng.h"

namespace plantnerf::mesh {
namespace {

std::vector<Eigen::Vector3f> Directions(const MeshOptions& options) {
  std::vector<Eigen::Vector3f> dirs = options.view_directions;
  if (dirs.empty()) {
    dirs = {Eigen::Vector3f::UnitX(), -Eigen::Vector3f::UnitX(), Eigen::Vector3f::UnitY(),
            -Eigen::Vector3f::UnitY(), Eigen::Vector3f::UnitZ(), -Eigen::Vector3f::UnitZ()};
  }
  for (auto& d : dirs) d.normalize();
  return dirs;
}

// Colour, U_al, U_ep at the vertices (unit-box positions), moved to world afterwards.
void FinishMesh(Field& field, const SceneBox& box, const MeshOptions& options, TriangleMesh* mesh) {
  const int64_t n = static_cast<int64_t>(mesh->vertices.size());
  std::vector<float> xyz(3 * n), rgb, u_al, u_ep;
  for (int64_t v = 0; v < n; ++v) {
    for (int k = 0; k < 3; ++k) xyz[3 * v + k] = std::clamp(mesh->vertices[v][k], 0.0f, 1.0f);
  }
  PointUncertainty(field, xyz.data(), n, options, &rgb, &u_al, &u_ep);
  mesh->vertex_colors.resize(n);
  for (int64_t v = 0; v < n; ++v) {
    mesh->vertex_colors[v] = Eigen::Vector3f(rgb[3 * v], rgb[3 * v + 1], rgb[3 * v + 2]);
    mesh->vertices[v] = box.ToWorld(mesh->vertices[v]);
  }
  mesh->vertex_scalars[kUncertaintyAl] = std::move(u_al);
  mesh->vertex_scalars[kUncertaintyEp] = std::move(u_ep);
  mesh->ComputeVertexNormals();
}

double Quantile(std::vector<float> v, double p) {
  if (v.empty()) return 0.0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

}  // namespace

std::string FilterRuleName(FilterRule rule) { return rule == FilterRule::kPaper ? "paper" : "halfwidth"; }

bool ParseFilterRule(const std::string& name, FilterRule* rule) {
  if (name == "halfwidth") {
    *rule = FilterRule::kHalfWidth;
  } else if (name == "paper") {
    *rule = FilterRule::kPaper;
  } else {
    return false;
  }
  return true;
}

double FilterThreshold(const MeshOptions& options) {
  if (options.threshold_override > 0) return options.threshold_override;
  if (!std::isfinite(options.q_hat)) return std::numeric_limits<double>::infinity();
  if (options.filter_rule == FilterRule::kPaper) return options.filter_factor * options.q_hat;
  if (options.q_hat <= 0) return std::numeric_limits<double>::infinity();  // zero-width intervals
  const double r = options.color_tolerance / (options.filter_factor * options.q_hat);
  return std::max(0.0, r * r - options.epsilon);
}

bool MeshOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (resolution < 16 || resolution > 1024) return fail(fmt::format("resolution must be in [16, 1024] (got {})", resolution));
  if (!(voxel_size >= 0) || !std::isfinite(voxel_size)) return fail(fmt::format("voxel_size must be >= 0 (got {})", voxel_size));
  if (max_grid_points < 4096) return fail(fmt::format("max_grid_points must be >= 4096 (got {})", max_grid_points));
  if (!std::isfinite(iso) || iso < 0.0f) return fail(fmt::format("iso must be a density >= 0 (0: automatic; got {})", iso));
  if (!(filter_factor > 0.0) || !std::isfinite(filter_factor)) return fail(fmt::format("filter_factor must be > 0 (got {})", filter_factor));
  if (!(color_tolerance > 0.0) || !std::isfinite(color_tolerance)) return fail(fmt::format("color_tolerance must be > 0 (got {})", color_tolerance));
  if (!(epsilon > 0.0 && epsilon <= 1.0)) return fail(fmt::format("epsilon must be in (0, 1] (got {})", epsilon));
  if (std::isnan(q_hat) || q_hat < 0.0) return fail(fmt::format("q_hat must be >= 0 or +inf (got {})", q_hat));
  if (!(threshold_override >= 0.0) || !std::isfinite(threshold_override)) return fail(fmt::format("threshold_override must be >= 0 (got {})", threshold_override));
  if (!(connected_fraction >= 0 && connected_fraction <= 1)) return fail(fmt::format("connected_fraction must be in [0, 1] (got {})", connected_fraction));
  if (!up_in_world.allFinite()) return fail("up_in_world must be finite");
  if (!(connected_height >= 0) || !std::isfinite(connected_height)) return fail(fmt::format("connected_height must be >= 0 (got {})", connected_height));
  if (!(max_outside_fraction >= 0 && max_outside_fraction <= 1)) return fail(fmt::format("max_outside_fraction must be in [0, 1] (got {})", max_outside_fraction));
  if (max_iso_divisor < 1 || max_iso_divisor > 1024) return fail(fmt::format("max_iso_divisor must be in [1, 1024] (got {})", max_iso_divisor));
  if (mc_passes < 2) return fail(fmt::format("mc_passes must be >= 2 (got {})", mc_passes));
  for (const auto& d : view_directions) {
    if (!d.allFinite() || d.norm() == 0.0f) return fail("view_directions must be finite and non-zero");
  }
  if (block_size < 1 || block_size > 64) return fail(fmt::format("block_size must be in [1, 64] (got {})", block_size));
  if (batch_size < 1) return fail(fmt::format("batch_size must be >= 1 (got {})", batch_size));
  return components.IsValid(error);
}

Json MeshOptions::ToJson() const {
  Json dirs = Json::array();
  for (const auto& d : view_directions) dirs.push_back({d.x(), d.y(), d.z()});
  Json region = nullptr;
  if (!region_in_world.IsEmpty()) {
    region = {{"min", {region_in_world.min.x(), region_in_world.min.y(), region_in_world.min.z()}},
              {"max", {region_in_world.max.x(), region_in_world.max.y(), region_in_world.max.z()}}};
  }
  return {{"resolution", resolution}, {"region_in_world", region}, {"voxel_size", voxel_size},
          {"max_grid_points", max_grid_points}, {"keep_in_world", static_cast<bool>(keep_in_world)},
          {"iso", iso}, {"connected_fraction", connected_fraction}, {"max_iso_divisor", max_iso_divisor},
          {"up_in_world", {up_in_world.x(), up_in_world.y(), up_in_world.z()}}, {"connected_height", connected_height},
          {"outside_fraction", static_cast<bool>(outside_fraction)}, {"max_outside_fraction", max_outside_fraction},
          {"filter", filter},
          {"filter_rule", FilterRuleName(filter_rule)}, {"filter_factor", filter_factor},
          {"color_tolerance", color_tolerance}, {"epsilon", epsilon},
          {"q_hat", std::isfinite(q_hat) ? Json(q_hat) : Json("inf")},
          {"threshold_override", threshold_override}, {"mc_passes", mc_passes},
          {"view_directions", dirs}, {"seed", seed}, {"block_size", block_size},
          {"min_component_faces", components.min_faces},
          {"min_component_area_fraction", components.min_area_fraction}};
}

Json MeshSummary::ToJson() const {
  Json trials = Json::array();
  for (const auto& [t_iso, t_fraction, t_height, t_outside] : iso_trials) {
    trials.push_back({{"iso", t_iso}, {"largest_component_face_fraction", t_fraction},
                      {"largest_component_height", t_height},
                      {"vertices_outside_masks_fraction", t_outside >= 0 ? Json(t_outside) : Json(nullptr)}});
  }
  return {{"grid", {grid_nx, grid_ny, grid_nz}}, {"points_sampled", points_sampled},
          {"points_inside", points_inside}, {"points_filtered", points_filtered},
          {"points_outside_keep", points_outside_keep}, {"grid_note", grid_note},
          {"threshold", std::isfinite(threshold) ? Json(threshold) : Json("inf")}, {"iso", iso},
          {"iso_note", iso_note}, {"iso_trials", trials},
          {"mean_u_total_inside", mean_u_total_inside},
          {"u_total_quantiles", {{"p50", u_total_p50}, {"p90", u_total_p90}, {"p99", u_total_p99}}},
          {"filter_rule", filter_rule}, {"faces_unfiltered", faces_unfiltered},
          {"faces_filtered", faces_filtered}, {"components_removed", components_removed},
          {"voxel_size", voxel_size},
          {"seconds", seconds}, {"message", message}};
}

void PointUncertainty(Field& field, const float* positions, int64_t n, const MeshOptions& options,
                      std::vector<float>* rgb, std::vector<float>* u_al, std::vector<float>* u_ep) {
  const std::vector<Eigen::Vector3f> dirs = Directions(options);
  const int passes = options.mc_passes;
  rgb->assign(3 * n, 0.0f);
  u_al->assign(n, 0.0f);
  u_ep->assign(n, 0.0f);
  auto ws = field.MakeWorkspace();
  FieldOutput out;
  std::vector<float> dir_buffer;
  for (int64_t begin = 0; begin < n; begin += options.batch_size) {
    const int64_t m = std::min(options.batch_size, n - begin);
    const float* pos = positions + 3 * begin;
    dir_buffer.resize(3 * m);
    for (const Eigen::Vector3f& d : dirs) {
      for (int64_t i = 0; i < m; ++i) {
        for (int k = 0; k < 3; ++k) dir_buffer[3 * i + k] = d[k];
      }
      // Welford's running mean and sum of squared deviations, per point (in double).
      std::vector<double> mean(3 * m, 0.0), m2(m, 0.0);
      for (int k = 0; k < passes; ++k) {
        field.Forward(pos, dir_buffer.data(), m, DropoutMode::FixedPass(DeriveSeed(options.seed, k)),
                      &out, ws.get());
        for (int64_t i = 0; i < m; ++i) {
          double delta_sq = 0.0;
          for (int c = 0; c < 3; ++c) {
            const double x = out.rgb[3 * i + c];
            const double delta = x - mean[3 * i + c];
            mean[3 * i + c] += delta / (k + 1);
            delta_sq += delta * (x - mean[3 * i + c]);
          }
          m2[i] += delta_sq;
          (*u_al)[begin + i] += out.beta[i];
        }
      }
      for (int64_t i = 0; i < m; ++i) {
        for (int c = 0; c < 3; ++c) (*rgb)[3 * (begin + i) + c] += static_cast<float>(mean[3 * i + c]);
        // Per-channel variance (trace / 3), the convention of β and of the uncertainty maps.
        (*u_ep)[begin + i] += static_cast<float>(m2[i] / (3.0 * (passes - 1)));
      }
    }
  }
  const float nd = static_cast<float>(dirs.size());
  for (auto& x : *rgb) x /= nd;
  for (auto& x : *u_ep) x /= nd;
  for (auto& x : *u_al) x /= nd * passes;
}

LargestComponent LargestComponentOf(const TriangleMesh& mesh, const Eigen::Vector3f& up) {
  LargestComponent out;
  int n = 0;
  const std::vector<int> of = FaceComponents(mesh, &n);
  if (of.empty()) return out;
  std::vector<int64_t> faces(static_cast<size_t>(n), 0);
  for (int c : of) ++faces[static_cast<size_t>(c)];
  const auto largest = std::max_element(faces.begin(), faces.end());
  const int id = static_cast<int>(largest - faces.begin());
  out.face_fraction = static_cast<double>(*largest) / static_cast<double>(of.size());
  if (up.squaredNorm() > 0) {
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    for (size_t f = 0; f < of.size(); ++f) {
      if (of[f] != id) continue;
      for (int k = 0; k < 3; ++k) {
        const float h = mesh.vertices[mesh.faces[f][k]].dot(up.normalized());
        lo = std::min(lo, h);
        hi = std::max(hi, h);
      }
    }
    out.height = hi - lo;
  }
  return out;
}

double LargestComponentFraction(const TriangleMesh& mesh) {
  return LargestComponentOf(mesh, Eigen::Vector3f::Zero()).face_fraction;
}

bool OccupiedRegion(const OccupancyGrid& occupancy, Eigen::Vector3f* lo, Eigen::Vector3f* hi) {
  const int occ_res = occupancy.resolution();
  Eigen::Vector3i cmin = Eigen::Vector3i::Constant(occ_res), cmax = Eigen::Vector3i::Constant(-1);
  for (int k = 0; k < occ_res; ++k)
    for (int j = 0; j < occ_res; ++j)
      for (int i = 0; i < occ_res; ++i)
        if (occupancy.IsCellOccupied(i, j, k)) {
          cmin = cmin.cwiseMin(Eigen::Vector3i(i, j, k));
          cmax = cmax.cwiseMax(Eigen::Vector3i(i, j, k));
        }
  if (cmax.x() < 0) return false;
  *lo = ((cmin.array() - 1).cast<float>() / occ_res).max(0.0f).matrix();
  *hi = ((cmax.array() + 2).cast<float>() / occ_res).min(1.0f).matrix();
  return true;
}

MeshResult ExtractMesh(Field& field, const OccupancyGrid* occupancy, const SceneBox& box,
                       const MeshOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  std::string error;
  if (!options.IsValid(&error)) throw UserError("mesh options", error);
  MeshResult result;
  MeshSummary& summary = result.summary;

  // 1. Region: the given world box, else the occupied cells' bounding box plus one cell, in the
  // unit box.
  Eigen::Vector3f lo = Eigen::Vector3f::Zero(), hi = Eigen::Vector3f::Ones();
  const int occ_res = occupancy ? occupancy->resolution() : 0;
  if (occupancy && !OccupiedRegion(*occupancy, &lo, &hi)) {
    summary.message = "the occupancy grid has no occupied cell: empty mesh";
    return result;
  }
  if (!options.region_in_world.IsEmpty()) {
    lo = box.ToUnit(options.region_in_world.min.cast<float>()).cwiseMax(0.0f);
    hi = box.ToUnit(options.region_in_world.max.cast<float>()).cwiseMin(1.0f);
    if ((hi.array() <= lo.array()).any()) {
      summary.message = "the mesh region lies outside the scene box: empty mesh";
      return result;
    }
  }
  const Eigen::Vector3f extent = hi - lo;
  float h = extent.maxCoeff() / (options.resolution - 1);
  summary.grid_note = fmt::format("{} points along the longest side", options.resolution);
  if (options.voxel_size > 0) {
    h = static_cast<float>(options.voxel_size / box.scale);
    summary.grid_note = fmt::format("voxel {:.4g} (given)", options.voxel_size);
    if (extent.maxCoeff() / h + 1 > 1024) {
      h = extent.maxCoeff() / 1023;
      summary.grid_note += fmt::format(", capped to {:.4g} by the 1024-point side limit", h * box.scale);
    }
    const double points = static_cast<double>((extent / h).array().ceil().prod()) ;
    if (points > static_cast<double>(options.max_grid_points)) {
      h *= static_cast<float>(std::cbrt(points / static_cast<double>(options.max_grid_points)) * 1.01);
      summary.grid_note += fmt::format(", capped to {:.4g} by the {} M grid-point budget", h * box.scale,
                                       options.max_grid_points >> 20);
    }
  }
  // One padding layer on each side (always outside, so the surface closes).
  const Eigen::Vector3i dims = ((extent / h).array().ceil().cast<int>() + 3).matrix();
  ScalarGrid grid;
  grid.Resize(dims.x(), dims.y(), dims.z(), 0.0f);
  grid.spacing = Eigen::Vector3f::Constant(h);
  grid.origin = lo - Eigen::Vector3f::Constant(h);
  summary.voxel_size = static_cast<double>(h) * box.scale;
  summary.grid_nx = dims.x();
  summary.grid_ny = dims.y();
  summary.grid_nz = dims.z();

  // Block mask: a block is sampled when it overlaps an occupied cell (dilated by one cell).
  float iso = options.iso > 0.0f ? options.iso : static_cast<float>(std::log(2.0) / h);
  summary.iso = iso;
  MarchingCubesOptions mc;
  mc.iso = iso;
  mc.block_size = options.block_size;
  const int bs = options.block_size;
  const int bx = NumBlocks(dims.x(), bs), by = NumBlocks(dims.y(), bs), bz = NumBlocks(dims.z(), bs);
  mc.block_mask.assign(static_cast<size_t>(bx) * by * bz, occupancy ? 0 : 1);
  if (occupancy) {
    for (int kb = 0; kb < bz; ++kb)
      for (int jb = 0; jb < by; ++jb)
        for (int ib = 0; ib < bx; ++ib) {
          const Eigen::Vector3f b0 = grid.Position(ib * bs, jb * bs, kb * bs);
          const Eigen::Vector3f b1 = grid.Position((ib + 1) * bs, (jb + 1) * bs, (kb + 1) * bs);
          const Eigen::Vector3i c0 = ((b0.array() * occ_res).floor().cast<int>() - 1).max(0).matrix();
          const Eigen::Vector3i c1 = ((b1.array() * occ_res).floor().cast<int>() + 1).min(occ_res - 1).matrix();
          bool any = false;
          for (int k = c0.z(); k <= c1.z() && !any; ++k)
            for (int j = c0.y(); j <= c1.y() && !any; ++j)
              for (int i = c0.x(); i <= c1.x() && !any; ++i) any = occupancy->IsCellOccupied(i, j, k);
          mc.block_mask[ib + static_cast<size_t>(bx) * (jb + static_cast<size_t>(by) * kb)] = any;
        }
  }
  // Sample σ at the interior points of marked blocks.
  std::vector<int64_t> point_ids;
  std::vector<char> listed(grid.values.size(), 0);
  for (int kb = 0; kb < bz; ++kb)
    for (int jb = 0; jb < by; ++jb)
      for (int ib = 0; ib < bx; ++ib) {
        if (!mc.block_mask[ib + static_cast<size_t>(bx) * (jb + static_cast<size_t>(by) * kb)]) continue;
        for (int k = std::max(kb * bs, 1); k <= std::min((kb + 1) * bs, dims.z() - 2); ++k)
          for (int j = std::max(jb * bs, 1); j <= std::min((jb + 1) * bs, dims.y() - 2); ++j)
            for (int i = std::max(ib * bs, 1); i <= std::min((ib + 1) * bs, dims.x() - 2); ++i) {
              const int64_t id = grid.Index(i, j, k);
              if (!listed[id] && options.keep_in_world &&
                  !options.keep_in_world(box.ToWorld(grid.Position(i, j, k)))) {
                listed[id] = 1;
                ++summary.points_outside_keep;
                continue;
              }
              if (!listed[id]) {
                listed[id] = 1;
                point_ids.push_back(id);
              }
            }
      }
  std::sort(point_ids.begin(), point_ids.end());
  summary.points_sampled = static_cast<int64_t>(point_ids.size());
  auto position_of = [&](int64_t id) {
    const int i = static_cast<int>(id % dims.x());
    const int j = static_cast<int>((id / dims.x()) % dims.y());
    const int k = static_cast<int>(id / (static_cast<int64_t>(dims.x()) * dims.y()));
    return grid.Position(i, j, k);
  };
  std::vector<float> xyz(3 * point_ids.size()), sigma(point_ids.size());
  for (size_t p = 0; p < point_ids.size(); ++p) {
    const Eigen::Vector3f x = position_of(point_ids[p]).cwiseMax(0.0f).cwiseMin(1.0f);
    for (int k = 0; k < 3; ++k) xyz[3 * p + k] = x[k];
  }
  for (size_t begin = 0; begin < point_ids.size(); begin += options.batch_size) {
    const int64_t m = std::min<int64_t>(options.batch_size, point_ids.size() - begin);
    field.DensityOnly(xyz.data() + 3 * begin, m, sigma.data() + begin);
  }
  for (size_t p = 0; p < point_ids.size(); ++p) grid.values[point_ids[p]] = sigma[p];

  // 1b. Automatic iso: the highest rung of ln 2 / (k h) whose mesh is one plant, as tall as the
  // plant when its height is given (unit-box vertices: heights are scaled to world units).
  if (options.iso <= 0.0f && options.connected_fraction > 0) {
    double best_score = -1.0, best_fraction = 0.0, best_height = 0.0;
    float best_iso = iso;
    bool reached = false;
    std::string stopped_by_masks;
    double first_outside = -1.0;
    for (double k = 1; k <= options.max_iso_divisor * 1.0001; k *= std::sqrt(2.0)) {
      MarchingCubesOptions trial = mc;
      trial.iso = static_cast<float>(std::log(2.0) / (k * h));
      const TriangleMesh m = RemoveSmallComponents(MarchingCubes(grid, trial), options.components);
      const LargestComponent c = LargestComponentOf(m, options.up_in_world);
      const double height = c.height * box.scale;
      const double height_ratio = options.connected_height > 0 ? std::min(1.0, height / options.connected_height) : 1.0;
      double outside = -1.0;
      if (options.outside_fraction) {
        std::vector<Eigen::Vector3f> world(m.vertices.size());
        for (size_t v = 0; v < world.size(); ++v) world[v] = box.ToWorld(m.vertices[v]);
        outside = options.outside_fraction(world);
      }
      summary.iso_trials.push_back({trial.iso, c.face_fraction, height, outside});
      const double score = std::min(1.0, c.face_fraction / options.connected_fraction) * height_ratio;
      // A rung the masks disown (more vertices outside them than the first rung's, by more than
      // max_outside_fraction) ends the ladder: lower rungs only grow the surface outwards.
      if (first_outside < 0) first_outside = outside;
      const bool disowned = outside > first_outside + options.max_outside_fraction;
      if (disowned) stopped_by_masks = fmt::format(", stopped by the masks: {:.1f} % of the vertices outside at iso {:.4g}",
                                                   100.0 * outside, trial.iso);
      if (disowned && best_score >= 0) break;
      if (score > best_score + 1e-9) {
        best_score = score;
        best_iso = trial.iso;
        best_fraction = c.face_fraction;
        best_height = height;
      }
      if (disowned) break;
      if (c.face_fraction >= options.connected_fraction && height_ratio >= 1.0) {
        reached = true;
        break;
      }
    }
    iso = best_iso;
    mc.iso = iso;
    summary.iso = iso;
    summary.iso_note = fmt::format(
        "ln 2 / ({:.3g} voxels): largest component {:.1f} % of the faces{}{}{}", std::log(2.0) / (iso * h),
        100.0 * best_fraction,
        options.connected_height > 0 ? fmt::format(", {:.4g} of {:.4g} tall", best_height, options.connected_height) : "",
        stopped_by_masks, reached ? "" : " (no rung reached the targets: the best one)");
  }

  // 2–3. Uncertainty at the inside points, filter.
  ScalarGrid filtered = grid;
  summary.threshold = FilterThreshold(options);
  summary.filter_rule = options.threshold_override > 0 ? "override" : FilterRuleName(options.filter_rule);
  std::vector<float> inside_xyz;
  std::vector<int64_t> inside_ids;
  for (size_t p = 0; p < point_ids.size(); ++p) {
    if (sigma[p] > iso) {
      inside_ids.push_back(point_ids[p]);
      inside_xyz.insert(inside_xyz.end(), xyz.begin() + 3 * p, xyz.begin() + 3 * p + 3);
    }
  }
  summary.points_inside = static_cast<int64_t>(inside_ids.size());
  if (options.filter && !inside_ids.empty()) {
    std::vector<float> rgb, u_al, u_ep;
    PointUncertainty(field, inside_xyz.data(), summary.points_inside, options, &rgb, &u_al, &u_ep);
    double total = 0.0;
    std::vector<float> u_total(inside_ids.size());
    for (size_t q = 0; q < inside_ids.size(); ++q) {
      const double u = static_cast<double>(u_al[q]) + u_ep[q];
      u_total[q] = static_cast<float>(u);
      total += u;
      if (u > summary.threshold) {
        filtered.values[inside_ids[q]] = 0.0f;
        ++summary.points_filtered;
      }
    }
    summary.mean_u_total_inside = total / inside_ids.size();
    summary.u_total_p50 = Quantile(u_total, 0.5);
    summary.u_total_p90 = Quantile(u_total, 0.9);
    summary.u_total_p99 = Quantile(u_total, 0.99);
  }

  // 4–5. Marching cubes, components, attributes.
  auto build = [&](const ScalarGrid& g, ComponentFilterSummary* cs) {
    TriangleMesh m = MarchingCubes(g, mc);
    m = RemoveSmallComponents(m, options.components, cs);
    FinishMesh(field, box, options, &m);
    return m;
  };
  ComponentFilterSummary unfiltered_cs, filtered_cs;
  result.unfiltered = build(grid, &unfiltered_cs);
  if (options.filter) {
    result.filtered = summary.points_filtered > 0 ? build(filtered, &filtered_cs) : result.unfiltered;
    if (summary.points_filtered == 0) filtered_cs = unfiltered_cs;
  } else {
    result.filtered = result.unfiltered;
    filtered_cs = unfiltered_cs;
  }
  summary.faces_unfiltered = static_cast<int64_t>(result.unfiltered.NumFaces());
  summary.faces_filtered = static_cast<int64_t>(result.filtered.NumFaces());
  summary.components_removed = filtered_cs.components_before - filtered_cs.components_kept;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  summary.message = fmt::format(
      "mesh: grid {}x{}x{} ({}), iso {:.4g} ({}), {} points sampled, {} inside, {} removed by U_total > {:.4g} ({} rule); "
      "{} faces filtered / {} unfiltered, {} tiny components dropped, {:.1f} s",
      dims.x(), dims.y(), dims.z(), summary.grid_note, iso, summary.iso_note.empty() ? "given" : summary.iso_note, summary.points_sampled, summary.points_inside,
      summary.points_filtered, summary.threshold, summary.filter_rule, summary.faces_filtered, summary.faces_unfiltered,
      summary.components_removed, summary.seconds);
  LogInfo("{}", summary.message);
  return result;
}

}  // namespace plantnerf::mesh
