#include "core/geometry/rigid3.h"

#include <gtest/gtest.h>

#include <random>

#include "tests/testing.h"

namespace plantnerf {
namespace {

Rigid3 RandomRigid(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return Rigid3(q.normalized(), Eigen::Vector3d(n(rng), n(rng), n(rng)) * 3);
}

TEST(Rigid3, ComposeInverseAndApply) {
  std::mt19937_64 rng(testing::kTestSeed);
  for (int i = 0; i < 50; ++i) {
    const Rigid3 b_from_a = RandomRigid(rng), c_from_b = RandomRigid(rng);
    const Eigen::Vector3d x(0.3, -1.2, 2.5);
    EXPECT_TRUE(((c_from_b * b_from_a) * x).isApprox(c_from_b * (b_from_a * x), 1e-12));
    EXPECT_TRUE((b_from_a.Inverse() * (b_from_a * x)).isApprox(x, 1e-12));
    const Matrix3x4d m = b_from_a.ToMatrix();
    EXPECT_TRUE((m.leftCols<3>() * x + m.col(3)).isApprox(b_from_a * x, 1e-12));
    const Rigid3 back = Rigid3::FromMatrix(m);
    EXPECT_TRUE((back * x).isApprox(b_from_a * x, 1e-12));
    EXPECT_TRUE(Rigid3::FromMatrix4(b_from_a.ToMatrix4()).ToMatrix().isApprox(m, 1e-12));
  }
}

TEST(Rigid3, CameraCentreAndViewingDirection) {
  // A camera at (0,0,-5) looking along +z of the world.
  Rigid3 cam_from_world(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 5));
  EXPECT_TRUE(CameraCenterInWorld(cam_from_world).isApprox(Eigen::Vector3d(0, 0, -5)));
  EXPECT_TRUE(ViewingDirectionInWorld(cam_from_world).isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE(cam_from_world.Inverse().translation.isApprox(Eigen::Vector3d(0, 0, -5)));
}

TEST(Rigid3, IsRotationMatrix) {
  std::string why;
  EXPECT_TRUE(IsRotationMatrix(Eigen::Matrix3d::Identity(), 1e-3, &why));
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  m(0, 1) = 0.1;
  EXPECT_FALSE(IsRotationMatrix(m, 1e-3, &why));
  EXPECT_NE(why.find("orthonormal"), std::string::npos);
  m = Eigen::Matrix3d::Identity();
  m(2, 2) = -1;
  EXPECT_FALSE(IsRotationMatrix(m, 1e-3, &why));
  EXPECT_NE(why.find("determinant"), std::string::npos);
  m = Eigen::Matrix3d::Identity();
  m(1, 1) = std::nan("");
  EXPECT_FALSE(IsRotationMatrix(m, 1e-3, &why));
  EXPECT_TRUE(IsRotationMatrix(NearestRotation(Eigen::Matrix3d::Identity() * 2.0 + Eigen::Matrix3d::Constant(0.01))));
}

TEST(Sim3, UmeyamaRecoversKnownSimilarity) {
  std::mt19937_64 rng(testing::kTestSeed);
  std::normal_distribution<double> n(0, 1);
  Sim3 truth;
  truth.scale = 2.5;
  truth.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  truth.translation = Eigen::Vector3d(1, -2, 0.5);
  std::vector<Eigen::Vector3d> src, dst;
  for (int i = 0; i < 20; ++i) {
    src.emplace_back(n(rng), n(rng), n(rng));
    dst.push_back(truth * src.back());
  }
  const auto est = EstimateSim3Umeyama(src, dst);
  ASSERT_TRUE(est.has_value());
  EXPECT_NEAR(est->scale, truth.scale, 1e-9);
  EXPECT_LT(est->rotation.angularDistance(truth.rotation), 1e-9);
  EXPECT_TRUE(est->translation.isApprox(truth.translation, 1e-9));
  const Sim3 inv = est->Inverse();
  EXPECT_TRUE((inv * (*est * src[0])).isApprox(src[0], 1e-9));
}

TEST(Sim3, UmeyamaRejectsDegenerateInput) {
  std::vector<Eigen::Vector3d> a = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_FALSE(EstimateSim3Umeyama(a, a).has_value());
  std::vector<Eigen::Vector3d> line = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};
  EXPECT_FALSE(EstimateSim3Umeyama(line, line).has_value());
  std::vector<Eigen::Vector3d> b = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_FALSE(EstimateSim3Umeyama(a, b).has_value());  // size mismatch
}

TEST(Sim3, TransformCamFromWorldMovesCentres) {
  Sim3 b_from_a;
  b_from_a.scale = 3;
  b_from_a.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()));
  b_from_a.translation = Eigen::Vector3d(1, 2, 3);
  std::mt19937_64 rng(testing::kTestSeed);
  const Rigid3 cam_from_a = RandomRigid(rng);
  const Rigid3 cam_from_b = b_from_a.TransformCamFromWorld(cam_from_a);
  EXPECT_TRUE(CameraCenterInWorld(cam_from_b)
                  .isApprox(b_from_a * CameraCenterInWorld(cam_from_a), 1e-12));
  EXPECT_TRUE(ViewingDirectionInWorld(cam_from_b)
                  .isApprox(b_from_a.rotation * ViewingDirectionInWorld(cam_from_a), 1e-12));
}

}  // namespace
}  // namespace plantnerf
