// Uncertainty-filtered mesh extraction from a trained field (paper §3.5):
//  1. the grid covers the bounding box of the occupancy grid's occupied cells (plus one cell), or
//     `region_in_world` when set (the plant box of the visual hull), with `resolution` points
//     along its longest side or a spacing of `voxel_size`; density σ is sampled only in blocks
//     that overlap occupied cells (the rest is empty), σ := 0 where `keep_in_world` says no (outside
//     the hull), and the outer layer is set to 0 so every surface closes;
//  1b. with iso 0, the iso is the highest rung of ln 2 / (k · spacing), k = 1, √2, 2 …, whose mesh is one plant
//     (MeshOptions::connected_fraction);
//  2. at every grid point with σ > iso, K MC-dropout passes (one mask per pass,
//     DropoutMode::FixedPass) for D view directions give the point's colour mean,
//     U_ep(x) = 1/(3(K−1)) Σ_k ‖c_k − c̄‖² (per channel, averaged over the directions) and
//     U_al(x) = mean β(x) (per channel too);
//  3. filter (FilterRule): by default σ := 0 where the point's conformal colour half-width,
//     filter_factor · q̂ · sqrt(U_total + ε), exceeds a colour tolerance τ (U_total = U_al + U_ep),
//     i.e. where U_total > (τ / (filter_factor · q̂))² − ε. The paper's literal rule, U_total >
//     filter_factor · q̂, compares a colour variance with the dimensionless score quantile q̂ and
//     removes almost nothing on real fields (docs/results.md); it stays available as kPaper;
//  4. marching cubes at `iso` on the filtered and on the unfiltered grid, tiny components
//     removed, vertices moved to world coordinates;
//  5. per vertex: colour (mean over passes and directions), U_al and U_ep (same estimator),
//     stored as vertex_colors and vertex_scalars "uncertainty_al" / "uncertainty_ep".
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <limits>
#include <tuple>
#include <utility>
#include <string>
#include <vector>

#include "core/field/field.h"
#include "core/field/occupancy_grid.h"
#include "core/geometry/aabb.h"
#include "core/geometry/triangle_mesh.h"
#include "core/mesh/mesh_topology.h"
#include "core/util/json.h"
#include "core/volume/sampling.h"

namespace plantnerf {
class ThreadPool;
}

namespace plantnerf::mesh {

// Name of the per-vertex aleatoric scalar in meshes, PLY ("uncertainty_al") and glb ("_UNCERTAINTY_AL").
inline constexpr const char* kUncertaintyAl = "uncertainty_al";
// Name of the per-vertex epistemic scalar ("uncertainty_ep" / "_UNCERTAINTY_EP").
inline constexpr const char* kUncertaintyEp = "uncertainty_ep";

// How the uncertainty filter turns q̂ into a U_total threshold (step 3 above).
enum class FilterRule {
  // Remove where filter_factor · q̂ · sqrt(U_total + ε) > color_tolerance: the conformal interval
  // of the point's colour (a colour distance, like τ) is wider than τ. Default.
  kHalfWidth,
  // Remove where U_total > filter_factor · q̂ (the paper's rule as written; a variance against a
  // dimensionless quantile).
  kPaper,
};
// "halfwidth" or "paper".
std::string FilterRuleName(FilterRule rule);
// Parses "halfwidth" / "paper"; false (and `rule` unchanged) for anything else.
bool ParseFilterRule(const std::string& name, FilterRule* rule);

// Options of ExtractMesh.
struct MeshOptions {
  int resolution = 192;        // grid points along the longest side of the occupied region (16…1024)
  // World box to sample instead of the occupied cells' box; empty (default): the occupancy's box.
  AlignedBox region_in_world;
  // > 0: the grid spacing in world units, instead of `resolution` (0). Capped so the longest side
  // has at most 1024 points and the grid at most max_grid_points (the summary says so).
  double voxel_size = 0.0;
  int64_t max_grid_points = int64_t{64} << 20;  // dense grid points (memory: ~9 bytes each), ≥ 4096
  // Where σ may be non-zero (world point → true); empty (default): everywhere.
  std::function<bool(const Eigen::Vector3f&)> keep_in_world;
  // Density iso-level σ (unit-box units, per unit of t in the unit box); 0: automatic, from
  // ln 2 / grid spacing — the density at which a ray crossing one grid cell is 50 % opaque —
  // down the rungs below (connected_fraction).
  float iso = 0.0f;
  // With iso 0: the highest of ln 2 / (k · spacing), k = 1, √2, 2, 2√2 … max_iso_divisor, whose mesh's
  // largest component holds at least this fraction of the faces (a plant is one connected
  // object; thin stems of a field trained on pixels that they only partly cover sit below ln 2 /
  // spacing), else the rung with the largest such fraction. 0: ln 2 / spacing as is.
  double connected_fraction = 0.9;
  int max_iso_divisor = 32;    // the lowest rung is ln 2 / (max_iso_divisor · spacing), 1…1024
  // With connected_height > 0, a rung must also make the largest component this tall (world
  // units) along up_in_world: a connected blob at the plant's foot is not the plant. A ladder
  // that reaches neither target takes the rung with the best min(1, fraction / target) ·
  // min(1, height / target).
  Eigen::Vector3f up_in_world = Eigen::Vector3f::Zero();
  double connected_height = 0.0;
  // Optional: the fraction of a rung's vertices (world coordinates) that the plant masks disown
  // (VerticesOutsideMasks). The ladder stops before a rung whose fraction exceeds the first
  // rung's by more than max_outside_fraction: a low iso that joins the plant through fog is not
  // the plant (the first rung's own fraction is the masks' disagreement with the densest surface).
  std::function<double(const std::vector<Eigen::Vector3f>&)> outside_fraction;
  double max_outside_fraction = 0.02;  // in [0, 1]
  bool filter = true;          // build the uncertainty-filtered mesh (else it equals the unfiltered one)
  FilterRule filter_rule = FilterRule::kHalfWidth;  // how q̂ becomes a U_total threshold
  double filter_factor = 1.5;  // the paper's 1.5: multiplies q̂ in either rule (> 0)
  // τ of FilterRule::kHalfWidth: the widest conformal colour half-width (Euclidean RGB distance,
  // colours in [0, 1]) a point may have and stay (> 0).
  double color_tolerance = 1.2;
  double epsilon = 1e-6;       // ε of the conformal score (the calibration store's), in (0, 1]
  double q_hat = std::numeric_limits<double>::infinity();  // conformal q̂(α); +∞: nothing is removed
  double threshold_override = 0.0;  // > 0: use this U_total threshold instead of the rule's
  int mc_passes = 8;           // K dropout passes per point (≥ 2)
  // View directions (world axes, normalised on use) that colour and uncertainty are averaged
  // over; empty: ±x, ±y, ±z.
  std::vector<Eigen::Vector3f> view_directions;
  uint64_t seed = 0x6d657368ULL;  // seeds of the dropout passes (pass k uses DeriveSeed(seed, k))
  int block_size = 8;          // marching-cubes block edge in cubes (sparse sampling granularity)
  ComponentFilterOptions components;  // removal of tiny disconnected pieces
  int64_t batch_size = 1 << 16;       // points per field call
  // Validates the options; writes what is wrong to `error`.
  bool IsValid(std::string* error) const;
  // Resolved options as JSON (for project.json / traits.json).
  Json ToJson() const;
};

// What ExtractMesh did.
struct MeshSummary {
  int grid_nx = 0, grid_ny = 0, grid_nz = 0;  // sample points per axis
  int64_t points_sampled = 0;     // grid points whose density was evaluated
  int64_t points_inside = 0;      // of those, σ > iso
  int64_t points_outside_keep = 0;  // grid points in sampled blocks set to 0 by keep_in_world
  std::string grid_note;          // how the spacing was chosen, and whether it was capped
  int64_t points_filtered = 0;    // inside points zeroed by the uncertainty filter
  double threshold = 0.0;         // U_total threshold used (+∞: no filtering)
  double iso = 0.0;               // density iso-level used (resolved when MeshOptions::iso is 0)
  std::string iso_note;           // how the automatic iso was chosen (empty: given or ln 2 / spacing)
  // The rungs tried: (iso, largest component's face fraction, its height in world units, the
  // fraction of vertices outside the masks or −1 when not measured).
  std::vector<std::tuple<double, double, double, double>> iso_trials;
  double mean_u_total_inside = 0; // mean U_total over the inside points
  // U_total quantiles (50 %, 90 %, 99 %) over the inside points (0 when not filtering).
  double u_total_p50 = 0, u_total_p90 = 0, u_total_p99 = 0;
  std::string filter_rule;        // FilterRuleName of the rule used
  int64_t faces_unfiltered = 0;   // faces of the unfiltered mesh (after component removal)
  int64_t faces_filtered = 0;     // faces of the filtered mesh (after component removal)
  int components_removed = 0;     // tiny components dropped (filtered mesh)
  double voxel_size = 0.0;        // grid spacing in world units (the scene's units)
  double seconds = 0.0;           // wall time
  std::string message;            // one line for the CLI / GUI
  // JSON object with every field.
  Json ToJson() const;
};

// Both meshes, in world coordinates, with colours, normals and the two uncertainty scalars.
struct MeshResult {
  TriangleMesh filtered;
  TriangleMesh unfiltered;
  MeshSummary summary;
};

// Per-point colour and uncertainty from K dropout passes × D directions (step 2 above).
// positions_in_unit_box: n×3. Writes rgb (n×3), u_al (n), u_ep (n). `field` is used through
// Forward (not thread-safe: one caller at a time).
void PointUncertainty(Field& field, const float* positions_in_unit_box, int64_t n,
                      const MeshOptions& options, std::vector<float>* rgb,
                      std::vector<float>* u_al, std::vector<float>* u_ep);

// The U_total threshold of `options` (step 3): +∞ when q̂ is not finite (nothing is removed),
// threshold_override when set, else the rule's value (≥ 0).
double FilterThreshold(const MeshOptions& options);

// The occupied cells' bounding box plus one cell, in the unit box (step 1's default region);
// false when no cell is occupied.
bool OccupiedRegion(const OccupancyGrid& occupancy, Eigen::Vector3f* lo, Eigen::Vector3f* hi);

// The largest connected component of a mesh: its share of the faces, its extent along `up`.
struct LargestComponent {
  double face_fraction = 0.0;  // 0 for an empty mesh
  double height = 0.0;         // max − min of vertex · up (mesh units); 0 when `up` is zero
};
// The largest component of `mesh`; `up` need not be unit (zero: no height).
LargestComponent LargestComponentOf(const TriangleMesh& mesh, const Eigen::Vector3f& up);
// The fraction of the faces in the largest connected component (0 for an empty mesh).
double LargestComponentFraction(const TriangleMesh& mesh);

// Runs the extraction. `grid` may be null (the whole unit box is sampled). Throws UserError for
// invalid options.
MeshResult ExtractMesh(Field& field, const OccupancyGrid* grid, const SceneBox& box,
                       const MeshOptions& options);

}  // namespace plantnerf::mesh
