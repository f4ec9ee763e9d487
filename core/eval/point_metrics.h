// Geometry metrics against ground truth: Chamfer distance and F-score between point sets (or
// meshes sampled to point sets), with a KD-tree (nanoflann). Definitions repeated in
// docs/metrics.md. Distances are in the units of the points (mm for ROMI, m for synth plants).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace plantnerf {
class ThreadPool;
}

namespace plantnerf::eval {

// A nearest-neighbour index over a fixed point set (the points are copied).
class PointIndex {
 public:
  // Builds the KD-tree. An empty set is allowed (every query then returns +∞).
  explicit PointIndex(std::vector<Eigen::Vector3f> points);
  ~PointIndex();
  PointIndex(const PointIndex&) = delete;
  PointIndex& operator=(const PointIndex&) = delete;

  // Number of points indexed.
  size_t size() const { return points_.size(); }
  // Euclidean distance from `query` to the nearest indexed point (+∞ when empty). Thread-safe.
  double NearestDistance(const Eigen::Vector3f& query) const;
  // Index (into the indexed set) of the point nearest to `query`; -1 when empty. Thread-safe.
  int64_t NearestIndex(const Eigen::Vector3f& query) const;
  // NearestDistance of every query, split over `pool` when given.
  std::vector<double> NearestDistances(const std::vector<Eigen::Vector3f>& queries,
                                       ThreadPool* pool = nullptr) const;

 private:
  struct Tree;
  std::vector<Eigen::Vector3f> points_;
  std::unique_ptr<Tree> tree_;  // null when there are no points
};

// Chamfer / F-score options.
struct PointMetricOptions {
  double threshold = 0.01;  // F-score distance τ, in point units (1 cm for metres)

  // True when τ > 0 and finite; otherwise writes why to `error` (if not null).
  bool IsValid(std::string* error) const;
};

// Chamfer distance and F-score of a reconstruction P against ground truth G:
//   accuracy     = mean_{p ∈ P} min_{g ∈ G} ‖p − g‖
//   completeness = mean_{g ∈ G} min_{p ∈ P} ‖g − p‖
//   chamfer      = (accuracy + completeness) / 2       (a set shifted by d has chamfer ≈ d)
//   precision    = |{p : d(p, G) < τ}| / |P|,  recall = |{g : d(g, P) < τ}| / |G|
//   f_score      = 2·precision·recall / (precision + recall)   (0 when both are 0)
struct PointMetrics {
  double accuracy = 0.0;      // P → G mean distance
  double completeness = 0.0;  // G → P mean distance
  double chamfer = 0.0;       // symmetric mean
  double precision = 0.0;     // fraction of P within τ of G
  double recall = 0.0;        // fraction of G within τ of P
  double f_score = 0.0;       // harmonic mean of precision and recall
  double threshold = 0.0;     // τ used
};

// Compares two point sets. Both must be non-empty (UserError naming which is empty).
PointMetrics ComparePointSets(const std::vector<Eigen::Vector3f>& reconstruction,
                              const std::vector<Eigen::Vector3f>& ground_truth,
                              const PointMetricOptions& options = {}, ThreadPool* pool = nullptr);

// Samples `count` points uniformly by area on a triangle mesh (vertices + faces, e.g.
// TriangleMesh::vertices / ::faces), deterministically from `seed`. A mesh with no faces or zero
// area is a UserError naming `where`.
std::vector<Eigen::Vector3f> SampleSurface(const std::vector<Eigen::Vector3f>& vertices,
                                           const std::vector<Eigen::Vector3i>& faces, int64_t count,
                                           uint64_t seed, const std::string& where = "mesh");

}  // namespace plantnerf::eval
