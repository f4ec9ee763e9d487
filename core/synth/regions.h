// Per-vertex region labels for the per-region uncertainty table (paper Table 11): leaf surface,
// leaf edge (within a distance of the leaf boundary), stem, fruit/flower, and occluded (seen by
// fewer than `min_views` cameras of a camera set, by ray-cast visibility).
#pragma once

#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/geometry/triangle_mesh.h"

namespace plantnerf::synth {

// Region of a vertex. Occluded wins over the organ-derived regions.
enum class RegionLabel : int {
  kNone = 0,         // vertex of no labelled face
  kLeafSurface = 1,  // leaf, farther than edge_distance_m from the blade boundary
  kLeafEdge = 2,     // leaf, within edge_distance_m of the blade boundary
  kStem = 3,         // stem, petiole, branch
  kFruit = 4,        // fruit or flower
  kOccluded = 5,     // seen by fewer than min_views cameras
};

// "leaf_surface", "leaf_edge", "stem", "fruit_flower", "occluded", "none".
std::string RegionName(RegionLabel label);

// Options of ComputeRegionLabels.
struct RegionOptions {
  double edge_distance_m = 0.0015; // leaf-edge band width, in the mesh's units (≥ 0)
  int min_views = 2;               // a vertex seen by fewer cameras is occluded (≥ 1)
  double depth_tolerance = 1e-3;   // relative distance slack of the visibility test (> 0)
  int num_threads = 0;             // 0 = all cores

  // True when every field is in range; otherwise writes the reason to *error.
  bool IsValid(std::string* error) const;
};

// Result of ComputeRegionLabels.
struct RegionLabels {
  std::vector<RegionLabel> labels;  // per vertex
  std::vector<int> views_seen;      // per vertex: cameras that see it (inside the image, unoccluded)
  std::vector<int> counts;          // number of vertices per RegionLabel value (size 6)
};

// Labels every vertex of `mesh` (needs face_labels as OrganLabel; the leaf-edge test uses the
// vertex scalar "edge_distance_m" when present). All cameras share `camera` (pinhole expected;
// distortion is honoured through Camera::Project). Throws UserError on invalid options.
RegionLabels ComputeRegionLabels(const TriangleMesh& mesh, const Camera& camera,
                                 const std::vector<Rigid3>& cams_from_world,
                                 const RegionOptions& options = {});

}  // namespace plantnerf::synth
