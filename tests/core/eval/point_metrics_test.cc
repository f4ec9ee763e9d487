// Chamfer distance and F-score sanity cases (issue 7, acceptance 2).
#include "core/eval/point_metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/util/check.h"
#include "core/util/threads.h"
#include "tests/testing.h"

namespace plantnerf::eval {
namespace {

// A unit cube's surface as 12 triangles.
void Cube(std::vector<Eigen::Vector3f>* v, std::vector<Eigen::Vector3i>* f) {
  *v = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  *f = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
        {2, 3, 7}, {2, 7, 6}, {1, 2, 6}, {1, 6, 5}, {0, 4, 7}, {0, 7, 3}};
}

TEST(PointMetrics, MeshWithItselfIsZero) {
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector3i> f;
  Cube(&v, &f);
  const auto p = SampleSurface(v, f, 5000, testing::kTestSeed);
  const PointMetrics m = ComparePointSets(p, p);
  EXPECT_EQ(m.chamfer, 0.0);
  EXPECT_EQ(m.f_score, 1.0);
  // Two independent samplings of the same surface: small but non-zero.
  const auto q = SampleSurface(v, f, 5000, testing::kTestSeed + 1);
  const PointMetrics mq = ComparePointSets(p, q);
  EXPECT_GT(mq.chamfer, 0.0);
  EXPECT_LT(mq.chamfer, 0.02);
  for (const auto& x : p) {
    EXPECT_GE(x.minCoeff(), -1e-6f);
    EXPECT_LE(x.maxCoeff(), 1.0f + 1e-6f);
  }
}

TEST(PointMetrics, ShiftedPlaneGivesShift) {
  // A square sampled, and the same samples moved by d along the normal: every nearest neighbour
  // is the point straight across, at distance exactly d.
  const std::vector<Eigen::Vector3f> v = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  const std::vector<Eigen::Vector3i> f = {{0, 1, 2}, {0, 2, 3}};
  const auto p = SampleSurface(v, f, 4000, testing::kTestSeed);
  for (double d : {0.005, 0.02, 0.1}) {
    std::vector<Eigen::Vector3f> q = p;
    for (auto& x : q) x.z() += static_cast<float>(d);
    ThreadPool pool(2);
    const PointMetrics m = ComparePointSets(q, p, {.threshold = 0.01}, &pool);
    EXPECT_NEAR(m.chamfer, d, 1e-6);
    EXPECT_NEAR(m.accuracy, d, 1e-6);
    EXPECT_NEAR(m.completeness, d, 1e-6);
    EXPECT_EQ(m.f_score, d < 0.01 ? 1.0 : 0.0);  // all within τ → 1; all beyond τ → 0
  }
}

TEST(PointMetrics, PartialReconstructionFScore) {
  // Reconstruction = half of the ground truth exactly: precision 1, recall ≈ 0.5.
  std::vector<Eigen::Vector3f> gt, rec;
  for (int i = 0; i < 100; ++i) {
    gt.emplace_back(i * 0.1f, 0, 0);
    if (i < 50) rec.emplace_back(i * 0.1f, 0, 0);
  }
  const PointMetrics m = ComparePointSets(rec, gt, {.threshold = 0.05});
  EXPECT_EQ(m.precision, 1.0);
  EXPECT_EQ(m.recall, 0.5);
  EXPECT_NEAR(m.f_score, 2 * 0.5 / 1.5, 1e-12);
  EXPECT_THROW(ComparePointSets({}, gt), UserError);
  EXPECT_THROW(SampleSurface(gt, {}, 10, 1), UserError);
  std::string error;
  EXPECT_TRUE(PointMetricOptions().IsValid(&error)) << error;
  EXPECT_FALSE(PointMetricOptions{.threshold = 0.0}.IsValid(&error));
}

TEST(PointIndex, NearestDistanceMatchesBruteForce) {
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector3i> f;
  Cube(&v, &f);
  const auto pts = SampleSurface(v, f, 2000, testing::kTestSeed + 2);
  const auto queries = SampleSurface(v, f, 200, testing::kTestSeed + 3);
  const PointIndex index(pts);
  for (const auto& q : queries) {
    double best = 1e9;
    for (const auto& p : pts) best = std::min(best, (p.cast<double>() - q.cast<double>()).norm());
    EXPECT_NEAR(index.NearestDistance(q), best, 1e-7);
  }
  EXPECT_TRUE(std::isinf(PointIndex({}).NearestDistance(queries[0])));
}

}  // namespace
}  // namespace plantnerf::eval
