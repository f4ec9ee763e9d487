// Mesh builders for plant organs: leaf blades, tubes (stems, petioles), spheres (fruits) and
// flowers. Used by the species generators in plant.cc; public so tests can check them.
#pragma once

#include <Eigen/Core>

#include <vector>

#include "core/geometry/triangle_mesh.h"

namespace plantnerf::synth {

// Shape of one leaf blade. Lengths in metres, angles in radians.
struct LeafShape {
  double length = 0.05;        // blade length along the midrib
  double max_width = 0.02;     // full width at the widest point
  double peak_at = 0.45;       // where along the blade (0..1) the width peaks
  double fullness = 0.8;       // exponent of the width profile (small = strap-like, large = pointy)
  int teeth = 6;               // serration teeth per side
  double tooth_depth = 0.08;   // serration depth as a fraction of the local half-width
  double elevation = 0.5;      // initial angle above the horizontal
  double droop = 0.6;          // total downward bend of the midrib from base to tip
  double cup = 0.15;           // edges lifted by cup × local half-width (negative = channel)
  double wave = 0.0;           // edge undulation amplitude as a fraction of the half-width
  double azimuth = 0.0;        // direction of the leaf in the horizontal plane
};

// Appends a leaf blade starting at `base` (label kLeaf). The blade is a single sheet (zero
// thickness, meant to be rendered two-sided). Writes the distance of each vertex to the blade
// boundary in the `edge_distance` array (parallel to the mesh's vertices; resized here).
// Returns the blade's one-sided area.
double AppendLeaf(const LeafShape& shape, const Eigen::Vector3d& base, const Eigen::Vector3f& color,
                  int length_segments, int width_segments, TriangleMesh* mesh,
                  std::vector<float>* edge_distance);

// Appends a tube along `points` with per-point `radii` (sizes equal, ≥ 2 points), with
// parallel-transport frames and end caps. Returns the tube's length.
double AppendTube(const std::vector<Eigen::Vector3d>& points, const std::vector<double>& radii,
                  const Eigen::Vector3f& color, int label, int sides, TriangleMesh* mesh,
                  std::vector<float>* edge_distance);

// Appends a UV sphere (label `label`).
void AppendSphere(const Eigen::Vector3d& center, double radius, const Eigen::Vector3f& color,
                  int label, int rings, int segments, TriangleMesh* mesh,
                  std::vector<float>* edge_distance);

// Appends a flower: `petals` small flat petals around `center` facing `axis`, and a centre
// sphere (label kFruit).
void AppendFlower(const Eigen::Vector3d& center, const Eigen::Vector3d& axis, double petal_length,
                  int petals, const Eigen::Vector3f& petal_color, TriangleMesh* mesh,
                  std::vector<float>* edge_distance);

// Point along a quadratic Bézier curve (p0, p1, p2) at t in [0, 1].
Eigen::Vector3d Bezier(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                       const Eigen::Vector3d& p2, double t);

}  // namespace plantnerf::synth
