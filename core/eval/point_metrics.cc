#include "core/eval/point_metrics.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>

#include "core/util/check.h"
#include "core/util/rng.h"
#include "core/util/threads.h"

namespace plantnerf::eval {

namespace {

// nanoflann dataset adaptor over a vector of points.
struct PointCloudAdaptor {
  const std::vector<Eigen::Vector3f>* points;
  size_t kdtree_get_point_count() const { return points->size(); }
  float kdtree_get_pt(size_t index, size_t dim) const { return (*points)[index][dim]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<
    nanoflann::L2_Simple_Adaptor<float, PointCloudAdaptor, float>, PointCloudAdaptor, 3, uint32_t>;

}  // namespace

struct PointIndex::Tree {
  PointCloudAdaptor adaptor;
  KdTree tree;
  explicit Tree(const std::vector<Eigen::Vector3f>* points)
      : adaptor{points}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {}
};

PointIndex::PointIndex(std::vector<Eigen::Vector3f> points) : points_(std::move(points)) {
  if (!points_.empty()) tree_ = std::make_unique<Tree>(&points_);
}

PointIndex::~PointIndex() = default;

double PointIndex::NearestDistance(const Eigen::Vector3f& query) const {
  if (tree_ == nullptr) return std::numeric_limits<double>::infinity();
  uint32_t index = 0;
  float dist_sq = 0.0f;
  tree_->tree.knnSearch(query.data(), 1, &index, &dist_sq);
  // Recompute in double from the found point (nanoflann's float sum may round).
  return (points_[index].cast<double>() - query.cast<double>()).norm();
}

int64_t PointIndex::NearestIndex(const Eigen::Vector3f& query) const {
  if (tree_ == nullptr) return -1;
  uint32_t index = 0;
  float dist_sq = 0.0f;
  tree_->tree.knnSearch(query.data(), 1, &index, &dist_sq);
  return index;
}

std::vector<double> PointIndex::NearestDistances(const std::vector<Eigen::Vector3f>& queries,
                                                 ThreadPool* pool) const {
  std::vector<double> out(queries.size());
  auto run = [&](int64_t begin, int64_t end, int) {
    for (int64_t i = begin; i < end; ++i) out[i] = NearestDistance(queries[i]);
  };
  if (pool == nullptr) {
    run(0, static_cast<int64_t>(queries.size()), 0);
  } else {
    pool->ParallelFor(0, static_cast<int64_t>(queries.size()), run);
  }
  return out;
}

bool PointMetricOptions::IsValid(std::string* error) const {
  if (!std::isfinite(threshold) || threshold <= 0.0) {
    if (error) *error = fmt::format("threshold must be finite and > 0, got {}", threshold);
    return false;
  }
  return true;
}

PointMetrics ComparePointSets(const std::vector<Eigen::Vector3f>& reconstruction,
                              const std::vector<Eigen::Vector3f>& ground_truth,
                              const PointMetricOptions& options, ThreadPool* pool) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("point metric options", error);
  if (reconstruction.empty()) {
    throw UserError("reconstruction", "no points to compare", "0 points", ">= 1 point");
  }
  if (ground_truth.empty()) {
    throw UserError("ground truth", "no points to compare", "0 points", ">= 1 point");
  }
  const PointIndex gt_index(ground_truth);
  const PointIndex rec_index(reconstruction);
  const std::vector<double> d_rec = gt_index.NearestDistances(reconstruction, pool);
  const std::vector<double> d_gt = rec_index.NearestDistances(ground_truth, pool);
  PointMetrics m;
  m.threshold = options.threshold;
  int64_t precise = 0, recalled = 0;
  for (double d : d_rec) {
    m.accuracy += d;
    precise += d < options.threshold ? 1 : 0;
  }
  for (double d : d_gt) {
    m.completeness += d;
    recalled += d < options.threshold ? 1 : 0;
  }
  m.accuracy /= static_cast<double>(d_rec.size());
  m.completeness /= static_cast<double>(d_gt.size());
  m.chamfer = 0.5 * (m.accuracy + m.completeness);
  m.precision = static_cast<double>(precise) / d_rec.size();
  m.recall = static_cast<double>(recalled) / d_gt.size();
  m.f_score =
      m.precision + m.recall > 0.0 ? 2.0 * m.precision * m.recall / (m.precision + m.recall) : 0.0;
  return m;
}

std::vector<Eigen::Vector3f> SampleSurface(const std::vector<Eigen::Vector3f>& vertices,
                                           const std::vector<Eigen::Vector3i>& faces, int64_t count,
                                           uint64_t seed, const std::string& where) {
  THROW_CHECK_GE(count, 0);
  if (faces.empty()) throw UserError(where, "mesh has no faces to sample", "0 faces", ">= 1 face");
  std::vector<double> cumulative(faces.size());
  double total = 0.0;
  for (size_t f = 0; f < faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (faces[f][k] < 0 || static_cast<size_t>(faces[f][k]) >= vertices.size()) {
        throw UserError(where, fmt::format("face {} has a vertex index out of range", f),
                        fmt::format("{}", faces[f][k]), fmt::format("< {}", vertices.size()));
      }
    }
    const Eigen::Vector3d a = vertices[faces[f][0]].cast<double>();
    const Eigen::Vector3d b = vertices[faces[f][1]].cast<double>();
    const Eigen::Vector3d c = vertices[faces[f][2]].cast<double>();
    total += 0.5 * (b - a).cross(c - a).norm();
    cumulative[f] = total;
  }
  if (!(total > 0.0)) throw UserError(where, "mesh has zero surface area", "0", "> 0");
  Rng rng(seed);
  std::vector<Eigen::Vector3f> points;
  points.reserve(count);
  for (int64_t i = 0; i < count; ++i) {
    const double r = rng.UniformDouble() * total;
    const size_t f = std::min<size_t>(
        faces.size() - 1,
        std::upper_bound(cumulative.begin(), cumulative.end(), r) - cumulative.begin());
    // Uniform in the triangle: reflect (u, v) back into the lower half of the unit square.
    double u = rng.UniformDouble(), v = rng.UniformDouble();
    if (u + v > 1.0) {
      u = 1.0 - u;
      v = 1.0 - v;
    }
    const Eigen::Vector3d a = vertices[faces[f][0]].cast<double>();
    const Eigen::Vector3d b = vertices[faces[f][1]].cast<double>();
    const Eigen::Vector3d c = vertices[faces[f][2]].cast<double>();
    points.push_back((a + u * (b - a) + v * (c - a)).cast<float>());
  }
  return points;
}

}  // namespace plantnerf::eval
