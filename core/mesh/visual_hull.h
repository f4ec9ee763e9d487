// The visual hull of the plant from its masks, and what the masks say about a mesh.
//
// ComputeVisualHull carves a voxel grid over a world box: a cell is plant when, in at least
// `min_inside_fraction` of the masked views whose image its centre falls in, its projected disc
// (the cell's bounding sphere, grown by `dilate_px` pixels) touches a plant pixel. The test uses
// each mask's exact Euclidean distance transform, so a stem thinner than a cell keeps its cells
// (the hull contains the object whenever the masks do). A coarse pass over the given box finds
// the plant; a second pass over that plant box (grown by a margin) gives the fine occupancy that
// the mesh stage zeroes the density outside of. Frames without a mask are ignored.
//
// VerticesOutsideMasks measures a mesh against the same masks: a vertex is outside when, among
// the masked views that see it (in front of the camera, inside the image), more than half have
// no plant pixel within `tolerance_px` of its projection. Occlusion does not matter: a mask is the
// silhouette of the whole plant, so a point on the plant projects inside it in every view.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/aabb.h"
#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/io/mask_io.h"
#include "core/util/json.h"
#include "core/util/threads.h"

namespace plantnerf::mesh {

// One posed view with its plant mask (an empty mask: the frame has none and is ignored).
struct MaskedView {
  Camera camera;          // intrinsics of the image the mask belongs to (any size: rescaled)
  Rigid3 cam_from_world;  // pose, OpenCV axes
  Mask mask;              // 255 = plant; may be empty
};

// Distance, in pixels, from every pixel centre to the nearest plant pixel centre (0 on plant;
// a large value everywhere when the mask has no plant pixel). Row-major, width·height.
std::vector<float> MaskDistanceTransform(const Mask& mask);

// A masked view ready for projection: its mask's distance transform and the intrinsics' scale to
// the mask. Holds a pointer to the MaskedView it was made from, which must outlive it.
struct PreparedMaskView {
  const MaskedView* view = nullptr;
  std::vector<float> distance;  // MaskDistanceTransform(view->mask)
  double sx = 1.0, sy = 1.0;    // mask pixels per camera pixel
  double focal = 1.0;           // mean focal length in mask pixels
};

// Prepares every view of `views` that has a mask (the others are left out), the distance
// transforms in parallel on `pool` when given. Compute this once and pass it to ComputeVisualHull
// and VerticesOutsideMasks: a distance transform of a 1440×1080 mask costs tens of milliseconds,
// and the iso ladder measures every rung against the same masks.
std::vector<PreparedMaskView> PrepareMaskViews(const std::vector<MaskedView>& views,
                                               ThreadPool* pool = nullptr);

// Options of ComputeVisualHull.
struct VisualHullOptions {
  int coarse_resolution = 96;   // cells along the longest side of the given (scene) box, 8…512
  int fine_resolution = 160;    // cells along the longest side of the plant box, 8…512
  double dilate_px = 3.0;       // masks are grown by this many pixels (pose and mask error), ≥ 0
  // A cell is plant when it is inside the (grown) mask in at least this fraction of the masked
  // views whose image its centre falls in, in (0, 1].
  double min_inside_fraction = 0.9;
  int min_views = 2;            // a cell seen by fewer masked views is not plant (≥ 1)
  double margin = 0.05;         // the plant box is grown by this fraction of its size per side, ≥ 0
  int occupancy_dilation = 2;   // the fine occupancy is dilated by this many cells, 0…8
  // The hull fails (empty, or the masks say nothing) when its coarse cells fill more than this
  // fraction of the given box, in (0, 1].
  double max_fill_fraction = 0.5;
  // Validates the options; writes what is wrong to `error` (may be null).
  bool IsValid(std::string* error = nullptr) const;
  // The options as JSON.
  Json ToJson() const;
};

// The hull: the plant box and the fine occupancy over it.
struct VisualHull {
  bool ok = false;             // false: no usable hull; `reason` says why
  std::string reason;          // why not (or empty)
  int views_with_masks = 0;    // masked views used
  AlignedBox plant_cells_box;  // world box of the fine plant cells (the plant's extent)
  AlignedBox plant_box;        // plant_cells_box grown by the margin and the dilation
  // Fine occupancy over plant_box: nx·ny·nz cells of edge `cell` from `origin`, x fastest,
  // dilated by occupancy_dilation cells.
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  double cell = 0.0;
  int nx = 0, ny = 0, nz = 0;
  std::vector<uint8_t> occupied;
  int64_t coarse_plant_cells = 0;  // plant cells of the coarse pass
  double coarse_fill_fraction = 0; // their fraction of the coarse grid
  int64_t fine_plant_cells = 0;    // plant cells of the fine pass (before dilation)
  // True when `x_in_world` lies in an occupied fine cell (false outside the grid or when !ok).
  bool Contains(const Eigen::Vector3d& x_in_world) const;
  // JSON summary (no occupancy).
  Json ToJson() const;
};

// Carves the hull of `views` inside `box_in_world` (see the file comment). Never throws for data
// reasons: a hull without masks, an empty one or one that fills the box comes back with ok =
// false and a reason. Throws UserError for invalid options.
VisualHull ComputeVisualHull(const std::vector<MaskedView>& views, const AlignedBox& box_in_world,
                             const VisualHullOptions& options = {});
// The same on views already prepared, the cells carved in parallel on `pool` when given (the
// result does not depend on the thread count).
VisualHull ComputeVisualHull(const std::vector<PreparedMaskView>& views, const AlignedBox& box_in_world,
                             const VisualHullOptions& options, ThreadPool* pool);

// What VerticesOutsideMasks found.
struct OutsideMasksSummary {
  int64_t vertices = 0;  // vertices seen by at least one masked view
  int64_t outside = 0;   // of those, outside the masks in more than half of the views seeing them
  // outside / vertices (0 when no vertex is seen).
  double Fraction() const { return vertices > 0 ? static_cast<double>(outside) / vertices : 0.0; }
};

// Measures `vertices_in_world` against the masks of `views` (see the file comment).
OutsideMasksSummary VerticesOutsideMasks(const std::vector<Eigen::Vector3f>& vertices_in_world,
                                         const std::vector<MaskedView>& views,
                                         double tolerance_px = 2.0);
// The same on views already prepared, the vertices split over `pool` when given.
OutsideMasksSummary VerticesOutsideMasks(const std::vector<Eigen::Vector3f>& vertices_in_world,
                                         const std::vector<PreparedMaskView>& views,
                                         double tolerance_px, ThreadPool* pool);

}  // namespace plantnerf::mesh
