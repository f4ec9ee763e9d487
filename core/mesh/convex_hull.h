// A small incremental 3-D convex hull (Clarkson–Shor style: each new point removes the faces it
// sees and closes the hole from the horizon), for the canopy volume of plant traits. O(n·h) for
// h hull faces; plenty for meshes of ~10⁵ vertices (measured in docs/performance.md).
#pragma once

#include <Eigen/Core>

#include <vector>

#include "core/geometry/triangle_mesh.h"

namespace plantnerf::mesh {

// The hull as a closed, outward-wound triangle mesh (vertices are a subset of the input). Fewer
// than 4 points, or all points (nearly) coplanar, give an empty mesh (volume 0). Deterministic.
TriangleMesh ConvexHull(const std::vector<Eigen::Vector3f>& points);

}  // namespace plantnerf::mesh
