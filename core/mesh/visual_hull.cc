#include "core/mesh/visual_hull.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "core/util/check.h"

namespace plantnerf::mesh {
namespace {

constexpr float kFar = 1e9f;

// Felzenszwalb–Huttenlocher 1-D squared distance transform of f (n values) into d.
void Edt1d(const float* f, int n, float* d, std::vector<int>& v, std::vector<float>& z) {
  v.assign(n, 0);
  z.assign(n + 1, 0.0f);
  int k = 0;
  v[0] = 0;
  z[0] = -std::numeric_limits<float>::infinity();
  z[1] = std::numeric_limits<float>::infinity();
  auto intersection = [&](int q, int p) {
    return ((f[q] + static_cast<float>(q) * q) - (f[p] + static_cast<float>(p) * p)) / (2.0f * (q - p));
  };
  for (int q = 1; q < n; ++q) {
    float s = intersection(q, v[k]);
    while (s <= z[k]) {  // z[0] = −∞ stops it
      --k;
      s = intersection(q, v[k]);
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = std::numeric_limits<float>::infinity();
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    const float dq = static_cast<float>(q - v[k]);
    d[q] = dq * dq + f[v[k]];
  }
}

// Projects x into a prepared view: false when behind the camera or outside the image; else the
// mask pixel index, the distance there and the depth.
bool Look(const PreparedMaskView& p, const Eigen::Vector3d& x_in_world, float* distance, double* depth) {
  const Eigen::Vector3d x = p.view->cam_from_world * x_in_world;
  if (x.z() <= 1e-9) return false;
  const Eigen::Vector2d px = p.view->camera.Project(x);
  const double u = px.x() * p.sx, v = px.y() * p.sy;
  const Mask& m = p.view->mask;
  if (!(u >= 0 && v >= 0 && u < m.width && v < m.height)) return false;
  const int i = std::min(static_cast<int>(u), m.width - 1), j = std::min(static_cast<int>(v), m.height - 1);
  *distance = p.distance[static_cast<size_t>(j) * m.width + i];
  *depth = x.z();
  return true;
}

// Carves a grid of cells of edge `cell` from `origin`; `candidate(i, j, k)` false skips a cell.
template <typename Candidate>
std::vector<uint8_t> Carve(const std::vector<PreparedMaskView>& views, const Eigen::Vector3d& origin,
                           double cell, const Eigen::Vector3i& n, const VisualHullOptions& o,
                           Candidate candidate, ThreadPool* pool, int64_t* count) {
  std::vector<uint8_t> occ(static_cast<size_t>(n.x()) * n.y() * n.z(), 0);
  const double radius = 0.5 * std::sqrt(3.0) * cell;
  const double max_outside = (1.0 - o.min_inside_fraction) * static_cast<double>(views.size());
  // Slices of k carved independently; each writes only its own cells and counts its own.
  const int threads = pool ? pool->num_threads() : 1;
  std::vector<int64_t> counts(static_cast<size_t>(threads), 0);
  auto slices = [&](int64_t k_begin, int64_t k_end, int thread) {
    for (int k = static_cast<int>(k_begin); k < k_end; ++k)
      for (int j = 0; j < n.y(); ++j)
        for (int i = 0; i < n.x(); ++i) {
          if (!candidate(i, j, k)) continue;
          const Eigen::Vector3d c = origin + cell * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
          int seen = 0, outside = 0;
          for (const PreparedMaskView& p : views) {
            float d;
            double depth;
            if (!Look(p, c, &d, &depth)) continue;
            ++seen;
            // The cell's disc in this view (sphere radius), the growth, and half a pixel diagonal.
            const double reach = p.focal * radius / depth + o.dilate_px + 0.7072;
            if (d > reach && ++outside > max_outside) break;
          }
          if (seen < o.min_views || outside > max_outside) continue;
          if (seen - outside >= o.min_inside_fraction * seen - 1e-9) {
            occ[i + static_cast<size_t>(n.x()) * (j + static_cast<size_t>(n.y()) * k)] = 1;
            ++counts[static_cast<size_t>(thread)];
          }
        }
  };
  if (pool) {
    pool->ParallelFor(0, n.z(), slices);
  } else {
    slices(0, n.z(), 0);
  }
  *count = 0;
  for (int64_t c : counts) *count += c;
  return occ;
}

// Box dilation of a 0/1 grid by r cells (separable maximum).
void Dilate(std::vector<uint8_t>* occ, const Eigen::Vector3i& n, int r) {
  if (r <= 0) return;
  const int64_t stride[3] = {1, n.x(), static_cast<int64_t>(n.x()) * n.y()};
  for (int axis = 0; axis < 3; ++axis) {
    const std::vector<uint8_t> src = *occ;
    for (int k = 0; k < n.z(); ++k)
      for (int j = 0; j < n.y(); ++j)
        for (int i = 0; i < n.x(); ++i) {
          const int idx3[3] = {i, j, k};
          const int64_t id = i + stride[1] * j + stride[2] * k;
          if (src[id]) continue;
          for (int d = -r; d <= r && !(*occ)[id]; ++d) {
            const int a = idx3[axis] + d;
            if (a < 0 || a >= n[axis] || d == 0) continue;
            if (src[id + d * stride[axis]]) (*occ)[id] = 1;
          }
        }
  }
}

Eigen::Vector3i CellsFor(const Eigen::Vector3d& size, double cell) {
  return (size / cell).array().ceil().cast<int>().max(1).matrix();
}

}  // namespace

std::vector<float> MaskDistanceTransform(const Mask& mask) {
  const int w = mask.width, h = mask.height;
  std::vector<float> g(static_cast<size_t>(w) * h);
  for (size_t p = 0; p < g.size(); ++p) g[p] = mask.pixels[p] ? 0.0f : kFar;
  std::vector<int> v;
  std::vector<float> z, col_in(h), col_out(h), row_out(w);
  for (int x = 0; x < w; ++x) {
    for (int y = 0; y < h; ++y) col_in[y] = g[static_cast<size_t>(y) * w + x];
    Edt1d(col_in.data(), h, col_out.data(), v, z);
    for (int y = 0; y < h; ++y) g[static_cast<size_t>(y) * w + x] = col_out[y];
  }
  for (int y = 0; y < h; ++y) {
    float* row = g.data() + static_cast<size_t>(y) * w;
    Edt1d(row, w, row_out.data(), v, z);
    for (int x = 0; x < w; ++x) row[x] = std::sqrt(row_out[x]);
  }
  return g;
}

bool VisualHullOptions::IsValid(std::string* error) const {
  if (coarse_resolution < 8 || coarse_resolution > 512) return FailValidation(error, fmt::format("hull coarse_resolution {} out of range, expected 8…512", coarse_resolution));
  if (fine_resolution < 8 || fine_resolution > 512) return FailValidation(error, fmt::format("hull fine_resolution {} out of range, expected 8…512", fine_resolution));
  if (!(dilate_px >= 0) || !std::isfinite(dilate_px)) return FailValidation(error, fmt::format("hull dilate_px {} must be ≥ 0", dilate_px));
  if (!(min_inside_fraction > 0 && min_inside_fraction <= 1)) return FailValidation(error, fmt::format("hull min_inside_fraction {} must be in (0, 1]", min_inside_fraction));
  if (min_views < 1) return FailValidation(error, fmt::format("hull min_views {} must be ≥ 1", min_views));
  if (!(margin >= 0) || !std::isfinite(margin)) return FailValidation(error, fmt::format("hull margin {} must be ≥ 0", margin));
  if (occupancy_dilation < 0 || occupancy_dilation > 8) return FailValidation(error, fmt::format("hull occupancy_dilation {} out of range, expected 0…8", occupancy_dilation));
  if (!(max_fill_fraction > 0 && max_fill_fraction <= 1)) return FailValidation(error, fmt::format("hull max_fill_fraction {} must be in (0, 1]", max_fill_fraction));
  return true;
}

Json VisualHullOptions::ToJson() const {
  return {{"coarse_resolution", coarse_resolution}, {"fine_resolution", fine_resolution},
          {"dilate_px", dilate_px}, {"min_inside_fraction", min_inside_fraction},
          {"min_views", min_views}, {"margin", margin}, {"occupancy_dilation", occupancy_dilation},
          {"max_fill_fraction", max_fill_fraction}};
}

bool VisualHull::Contains(const Eigen::Vector3d& x_in_world) const {
  if (!ok || occupied.empty()) return false;
  const Eigen::Vector3d g = (x_in_world - origin) / cell;
  if ((g.array() < 0).any()) return false;
  const int i = static_cast<int>(g.x()), j = static_cast<int>(g.y()), k = static_cast<int>(g.z());
  if (i >= nx || j >= ny || k >= nz) return false;
  return occupied[i + static_cast<size_t>(nx) * (j + static_cast<size_t>(ny) * k)] != 0;
}

Json VisualHull::ToJson() const {
  Json j = {{"ok", ok}, {"reason", reason}, {"views_with_masks", views_with_masks},
            {"coarse_plant_cells", coarse_plant_cells}, {"coarse_fill_fraction", coarse_fill_fraction},
            {"fine_plant_cells", fine_plant_cells}, {"cell", cell}, {"grid", {nx, ny, nz}}};
  if (!plant_cells_box.IsEmpty()) {
    j["plant_cells_box"] = {{"min", {plant_cells_box.min.x(), plant_cells_box.min.y(), plant_cells_box.min.z()}},
                            {"max", {plant_cells_box.max.x(), plant_cells_box.max.y(), plant_cells_box.max.z()}}};
  }
  if (!plant_box.IsEmpty()) {
    j["plant_box"] = {{"min", {plant_box.min.x(), plant_box.min.y(), plant_box.min.z()}},
                      {"max", {plant_box.max.x(), plant_box.max.y(), plant_box.max.z()}}};
  }
  return j;
}

std::vector<PreparedMaskView> PrepareMaskViews(const std::vector<MaskedView>& views, ThreadPool* pool) {
  std::vector<PreparedMaskView> out;
  for (const MaskedView& v : views) {
    if (v.mask.empty() || v.camera.width <= 0 || v.camera.height <= 0) continue;
    PreparedMaskView p;
    p.view = &v;
    p.sx = static_cast<double>(v.mask.width) / v.camera.width;
    p.sy = static_cast<double>(v.mask.height) / v.camera.height;
    p.focal = 0.5 * (v.camera.fx * p.sx + v.camera.fy * p.sy);
    out.push_back(std::move(p));
  }
  auto transform = [&out](int64_t begin, int64_t end, int) {
    for (int64_t i = begin; i < end; ++i) out[i].distance = MaskDistanceTransform(out[i].view->mask);
  };
  if (pool) {
    pool->ParallelFor(0, static_cast<int64_t>(out.size()), transform);
  } else {
    transform(0, static_cast<int64_t>(out.size()), 0);
  }
  return out;
}

VisualHull ComputeVisualHull(const std::vector<MaskedView>& views, const AlignedBox& box,
                             const VisualHullOptions& o) {
  return ComputeVisualHull(PrepareMaskViews(views), box, o, nullptr);
}

VisualHull ComputeVisualHull(const std::vector<PreparedMaskView>& prepared, const AlignedBox& box,
                             const VisualHullOptions& o, ThreadPool* pool) {
  std::string error;
  if (!o.IsValid(&error)) throw UserError("visual hull", error);
  THROW_CHECK(!box.IsEmpty());
  VisualHull hull;
  hull.views_with_masks = static_cast<int>(prepared.size());
  if (prepared.empty()) {
    hull.reason = "no frame has a plant mask";
    return hull;
  }
  if (hull.views_with_masks < o.min_views) {
    hull.reason = fmt::format("{} masked view(s), fewer than the {} a cell needs", hull.views_with_masks, o.min_views);
    return hull;
  }
  // Coarse pass over the whole box.
  const double coarse = box.Size().maxCoeff() / o.coarse_resolution;
  const Eigen::Vector3i nc = CellsFor(box.Size(), coarse);
  int64_t coarse_count = 0;
  const std::vector<uint8_t> coarse_occ =
      Carve(prepared, box.min, coarse, nc, o, [](int, int, int) { return true; }, pool, &coarse_count);
  hull.coarse_plant_cells = coarse_count;
  hull.coarse_fill_fraction = static_cast<double>(coarse_count) / static_cast<double>(coarse_occ.size());
  if (coarse_count == 0) {
    hull.reason = "the visual hull is empty (no cell is inside the masks of enough views)";
    return hull;
  }
  if (hull.coarse_fill_fraction > o.max_fill_fraction) {
    hull.reason = fmt::format("the visual hull fills {:.0f} % of the scene box (masks that say little)",
                              100.0 * hull.coarse_fill_fraction);
    return hull;
  }
  AlignedBox cells;
  for (int k = 0; k < nc.z(); ++k)
    for (int j = 0; j < nc.y(); ++j)
      for (int i = 0; i < nc.x(); ++i)
        if (coarse_occ[i + static_cast<size_t>(nc.x()) * (j + static_cast<size_t>(nc.y()) * k)]) {
          cells.Extend(box.min + coarse * Eigen::Vector3d(i, j, k));
          cells.Extend(box.min + coarse * Eigen::Vector3d(i + 1, j + 1, k + 1));
        }
  // Fine pass over the coarse cells' box (each coarse cell's test is conservative, so the plant
  // lies inside it), only in cells whose coarse cell or a neighbour is plant.
  const double fine = cells.Size().maxCoeff() / o.fine_resolution;
  const Eigen::Vector3i nf = CellsFor(cells.Size(), fine);
  std::vector<uint8_t> coarse_grown = coarse_occ;
  Dilate(&coarse_grown, nc, 1);
  auto candidate = [&](int i, int j, int k) {
    const Eigen::Vector3d c = cells.min + fine * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
    const Eigen::Vector3i g = ((c - box.min) / coarse).cast<int>().cwiseMax(0).cwiseMin(nc - Eigen::Vector3i::Ones());
    return coarse_grown[g.x() + static_cast<size_t>(nc.x()) * (g.y() + static_cast<size_t>(nc.y()) * g.z())] != 0;
  };
  int64_t fine_count = 0;
  std::vector<uint8_t> fine_occ = Carve(prepared, cells.min, fine, nf, o, candidate, pool, &fine_count);
  hull.fine_plant_cells = fine_count;
  if (fine_count == 0) {
    hull.reason = "the fine visual hull is empty";
    return hull;
  }
  AlignedBox plant;
  for (int k = 0; k < nf.z(); ++k)
    for (int j = 0; j < nf.y(); ++j)
      for (int i = 0; i < nf.x(); ++i)
        if (fine_occ[i + static_cast<size_t>(nf.x()) * (j + static_cast<size_t>(nf.y()) * k)]) {
          plant.Extend(cells.min + fine * Eigen::Vector3d(i, j, k));
          plant.Extend(cells.min + fine * Eigen::Vector3d(i + 1, j + 1, k + 1));
        }
  const Eigen::Vector3d grow = o.margin * plant.Size() + Eigen::Vector3d::Constant(o.occupancy_dilation * fine);
  hull.plant_cells_box = plant;
  hull.plant_box = AlignedBox(plant.min - grow, plant.max + grow);
  Dilate(&fine_occ, nf, o.occupancy_dilation);
  hull.origin = cells.min;
  hull.cell = fine;
  hull.nx = nf.x();
  hull.ny = nf.y();
  hull.nz = nf.z();
  hull.occupied = std::move(fine_occ);
  hull.ok = true;
  return hull;
}

OutsideMasksSummary VerticesOutsideMasks(const std::vector<Eigen::Vector3f>& vertices,
                                         const std::vector<MaskedView>& views, double tolerance_px) {
  return VerticesOutsideMasks(vertices, PrepareMaskViews(views), tolerance_px, nullptr);
}

OutsideMasksSummary VerticesOutsideMasks(const std::vector<Eigen::Vector3f>& vertices,
                                         const std::vector<PreparedMaskView>& prepared,
                                         double tolerance_px, ThreadPool* pool) {
  const int threads = pool ? pool->num_threads() : 1;
  std::vector<OutsideMasksSummary> parts(static_cast<size_t>(threads));
  auto count = [&](int64_t begin, int64_t end, int thread) {
    OutsideMasksSummary& s = parts[static_cast<size_t>(thread)];
    for (int64_t i = begin; i < end; ++i) {
      const Eigen::Vector3d x = vertices[static_cast<size_t>(i)].cast<double>();
      int seen = 0, outside = 0;
      for (const PreparedMaskView& p : prepared) {
        float d;
        double depth;
        if (!Look(p, x, &d, &depth)) continue;
        ++seen;
        if (d > tolerance_px) ++outside;
      }
      if (seen == 0) continue;
      ++s.vertices;
      if (2 * outside > seen) ++s.outside;
    }
  };
  if (pool) {
    pool->ParallelFor(0, static_cast<int64_t>(vertices.size()), count);
  } else {
    count(0, static_cast<int64_t>(vertices.size()), 0);
  }
  OutsideMasksSummary s;
  for (const OutsideMasksSummary& p : parts) {
    s.vertices += p.vertices;
    s.outside += p.outside;
  }
  return s;
}

}  // namespace plantnerf::mesh
