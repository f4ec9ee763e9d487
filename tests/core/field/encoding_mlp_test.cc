// Gradient checks (finite differences, see gradient_check.h) and behaviour of the encodings and
// the MLP with dropout.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/field/encoding.h"
#include "core/field/mlp.h"
#include "core/util/rng.h"
#include "core/util/threads.h"
#include "tests/core/field/gradient_check.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {

using testing::FiniteDifference;
using testing::RelativeError;

std::vector<float> RandomVector(Rng* rng, size_t n, float lo, float hi) {
  std::vector<float> v(n);
  for (float& x : v) x = lo + (hi - lo) * rng->Uniform();
  return v;
}

double Dot(const std::vector<float>& a, const std::vector<float>& b) {
  double s = 0.0;
  for (size_t i = 0; i < a.size(); ++i) s += static_cast<double>(a[i]) * b[i];
  return s;
}

// Frequency encoding, L = 10 (the paper's), with one band partly annealed.
// Step h = 2^-14 (h·2^9π ≈ 0.1, stencil error ~1e-6); tol 1e-3.
TEST(FrequencyEncoding, GradientMatchesFiniteDifferences) {
  Rng rng(testing::kTestSeed);
  FrequencyEncoding enc(3, 10, true);
  enc.SetAnnealing(0.55f, 2);
  EXPECT_GT(enc.BandWeight(6), 0.0f);
  EXPECT_LT(enc.BandWeight(6), 1.0f);
  const int m = 7;
  std::vector<float> x = RandomVector(&rng, 3 * m, -1.0f, 1.0f);
  std::vector<float> g = RandomVector(&rng, m * enc.OutputDim(), -1.0f, 1.0f);
  std::vector<float> out(m * enc.OutputDim()), dx(3 * m);
  auto loss = [&] {
    enc.Forward(x.data(), m, out.data());
    return Dot(out, g);
  };
  enc.Backward(x.data(), g.data(), m, dx.data());
  std::vector<double> fd, an;
  for (int i = 0; i < 3 * m; ++i) {
    fd.push_back(FiniteDifference(loss, &x[i], 1.0f / 16384));
    an.push_back(dx[i]);
  }
  EXPECT_LT(RelativeError(fd, an), 1e-3);
}

TEST(FrequencyEncoding, LayoutAndAnnealing) {
  FrequencyEncoding enc(3, 2, true);
  ASSERT_EQ(enc.OutputDim(), 3 + 12);
  const float x[3] = {0.25f, -0.5f, 0.0f};
  std::vector<float> out(15);
  enc.Forward(x, 1, out.data());
  EXPECT_FLOAT_EQ(out[0], 0.25f);
  EXPECT_NEAR(out[3], std::sin(0.25 * M_PI), 1e-6);   // band 0, sin, x
  EXPECT_NEAR(out[6], std::cos(0.25 * M_PI), 1e-6);   // band 0, cos, x
  EXPECT_NEAR(out[10], std::sin(-1.0 * M_PI), 1e-6);  // band 1, sin, y
  enc.SetAnnealing(0.0f, 1);
  enc.Forward(x, 1, out.data());
  EXPECT_FLOAT_EQ(enc.BandWeight(1), 0.0f);
  for (int i = 9; i < 15; ++i) EXPECT_EQ(out[i], 0.0f);
}

HashGridOptions SmallGrid() {
  HashGridOptions o;
  o.num_levels = 6;
  o.features_per_level = 2;
  o.log2_table_size = 10;  // 1024 entries: coarse levels dense, fine levels hashed
  o.base_resolution = 4;
  o.max_resolution = 64;
  o.init_scale = 0.5f;
  return o;
}

TEST(HashGridEncoding, DefaultsValidAndLevels) {
  std::string error;
  EXPECT_TRUE(HashGridOptions().IsValid(&error)) << error;
  HashGridEncoding enc(SmallGrid(), 1);
  EXPECT_EQ(enc.LevelResolution(0), 4);
  EXPECT_EQ(enc.LevelResolution(5), 64);
  EXPECT_TRUE(enc.LevelIsDense(0));   // 5³ = 125 ≤ 1024
  EXPECT_FALSE(enc.LevelIsDense(5));  // 65³ > 1024
  HashGridOptions bad = SmallGrid();
  bad.features_per_level = 3;
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_THROW(HashGridEncoding(bad, 1), UserError);
}

// Table gradient: the encoding is linear in the table, so FD is exact up to rounding.
// h = 2^-10; tol 1e-4.
TEST(HashGridEncoding, TableGradientMatchesFiniteDifferences) {
  Rng rng(testing::kTestSeed);
  HashGridEncoding enc(SmallGrid(), 2);
  enc.SetAnnealing(0.6f, 2);
  const int m = 40;
  std::vector<float> x = RandomVector(&rng, 3 * m, 0.0f, 1.0f);
  std::vector<float> g = RandomVector(&rng, m * enc.OutputDim(), -1.0f, 1.0f);
  std::vector<float> out(m * enc.OutputDim());
  enc.BackwardTable(x.data(), g.data(), m, nullptr);
  const auto& touched = enc.table()->touched_rows;
  ASSERT_FALSE(touched.empty());
  auto loss = [&] {
    enc.Forward(x.data(), m, out.data());
    return Dot(out, g);
  };
  std::vector<double> fd, an;
  const int F = 2;
  for (size_t k = 0; k < touched.size(); k += 7) {
    for (int f = 0; f < F; ++f) {
      const size_t idx = static_cast<size_t>(touched[k]) * F + f;
      fd.push_back(FiniteDifference(loss, &enc.table()->values[idx], 1.0f / 1024));
      an.push_back(enc.table()->grads[idx]);
    }
  }
  EXPECT_LT(RelativeError(fd, an), 1e-4);
  enc.ZeroGrad();
  EXPECT_TRUE(enc.table()->touched_rows.empty());
}

// ZeroGrad clears only the touched list; the next backward overwrites each row on its first
// touch, so the gradient after ZeroGrad equals that of a fresh table, row for row (rows touched
// before and not now, and stale NaNs, do not leak in).
TEST(HashGridEncoding, GradientAfterZeroGradEqualsFreshGradient) {
  Rng rng(testing::kTestSeed + 3);
  HashGridEncoding used(SmallGrid(), 2), fresh(SmallGrid(), 2);
  const int m = 200;
  const std::vector<float> x1 = RandomVector(&rng, 3 * m, 0.0f, 1.0f);
  const std::vector<float> x2 = RandomVector(&rng, 3 * m, 0.2f, 0.6f);
  const std::vector<float> g = RandomVector(&rng, m * used.OutputDim(), -1.0f, 1.0f);
  used.BackwardTable(x1.data(), g.data(), m, nullptr);
  for (uint32_t r : used.table()->touched_rows) used.table()->grads[2 * r] = NAN;
  used.ZeroGrad();
  ThreadPool pool(2);
  used.BackwardTable(x2.data(), g.data(), m, &pool);
  used.BackwardTable(x2.data(), g.data(), m, &pool);  // accumulates onto the first call
  fresh.BackwardTable(x2.data(), g.data(), m, nullptr);
  fresh.BackwardTable(x2.data(), g.data(), m, nullptr);
  ASSERT_EQ(used.table()->touched_rows, fresh.table()->touched_rows);
  int differing = 0;
  for (uint32_t r : fresh.table()->touched_rows)
    for (int f = 0; f < 2; ++f)
      differing += used.table()->grads[2 * r + f] != fresh.table()->grads[2 * r + f];
  EXPECT_EQ(differing, 0);
}

// The level-major gradient layout gives the same table gradient as the sample-major one.
TEST(HashGridEncoding, LevelMajorGradientLayoutMatchesSampleMajor) {
  Rng rng(testing::kTestSeed + 4);
  HashGridEncoding a(SmallGrid(), 4), b(SmallGrid(), 4);
  a.SetAnnealing(0.7f, 1);
  b.SetAnnealing(0.7f, 1);
  const int m = 700, L = SmallGrid().num_levels, F = SmallGrid().features_per_level;
  const std::vector<float> x = RandomVector(&rng, 3 * m, 0.0f, 1.0f);
  const std::vector<float> g = RandomVector(&rng, m * a.OutputDim(), -1.0f, 1.0f);
  std::vector<float> g_level(g.size());
  for (int s = 0; s < m; ++s)
    for (int l = 0; l < L; ++l)
      for (int f = 0; f < F; ++f) g_level[(l * m + s) * F + f] = g[s * L * F + l * F + f];
  ThreadPool pool(2);
  a.BackwardTable(x.data(), g.data(), m, &pool);
  b.BackwardTable(x.data(), g_level.data(), m, &pool,
                  HashGridEncoding::GradLayout::kLevelMajor);
  EXPECT_EQ(a.table()->touched_rows, b.table()->touched_rows);
  EXPECT_EQ(a.table()->grads, b.table()->grads);
}

// Position gradient (trilinear: FD is exact inside a cell; h = 2^-16 ≪ the finest cell 1/64).
TEST(HashGridEncoding, PositionGradientMatchesFiniteDifferences) {
  Rng rng(testing::kTestSeed + 1);
  HashGridEncoding enc(SmallGrid(), 3);
  const int m = 20;
  std::vector<float> x = RandomVector(&rng, 3 * m, 0.05f, 0.95f);
  std::vector<float> g = RandomVector(&rng, m * enc.OutputDim(), -1.0f, 1.0f);
  std::vector<float> out(m * enc.OutputDim()), dx(3 * m);
  enc.BackwardPositions(x.data(), g.data(), m, dx.data());
  auto loss = [&] {
    enc.Forward(x.data(), m, out.data());
    return Dot(out, g);
  };
  std::vector<double> fd, an;
  for (int i = 0; i < 3 * m; ++i) {
    fd.push_back(FiniteDifference(loss, &x[i], 1.0f / 65536));
    an.push_back(dx[i]);
  }
  EXPECT_LT(RelativeError(fd, an), 2e-3);  // a few samples may straddle a cell face
}

TEST(HashGridEncoding, ThreadedBackwardIsBitwiseEqualToSerial) {
  Rng rng(testing::kTestSeed);
  HashGridEncoding a(SmallGrid(), 4), b(SmallGrid(), 4);
  const int m = 3000;
  std::vector<float> x = RandomVector(&rng, 3 * m, 0.0f, 1.0f);
  std::vector<float> g = RandomVector(&rng, m * a.OutputDim(), -1.0f, 1.0f);
  ThreadPool pool(2);
  a.BackwardTable(x.data(), g.data(), m, nullptr);
  b.BackwardTable(x.data(), g.data(), m, &pool);
  EXPECT_EQ(a.table()->grads, b.table()->grads);  // levels are independent: same order per level
  EXPECT_EQ(a.table()->touched_rows, b.table()->touched_rows);
}

TEST(HashGridEncoding, ExtremeInputsStayFinite) {
  HashGridEncoding enc(SmallGrid(), 5);
  const float x[12] = {1e30f, -1e30f, NAN, 0.f, 1.f, 2.f, -0.f, INFINITY, -INFINITY, 0.5f, 0.5f,
                       0.5f};
  std::vector<float> out(4 * enc.OutputDim());
  enc.Forward(x, 4, out.data());
  for (float v : out) EXPECT_TRUE(std::isfinite(v));
}

TEST(SphericalHarmonics, FirstBandsAndOrthogonality) {
  // Monte-Carlo orthonormality of the 16 functions on the sphere (4π-normalised basis).
  Rng rng(testing::kTestSeed);
  const int n = 20000;
  std::vector<float> d(3 * n), sh(16 * n);
  for (int i = 0; i < n; ++i) {
    float v[3];
    double norm;
    do {
      for (float& c : v) c = 2.0f * rng.Uniform() - 1.0f;
      norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    } while (norm > 1.0 || norm < 1e-3);
    for (int a = 0; a < 3; ++a) d[3 * i + a] = static_cast<float>(v[a] / norm);
  }
  SphericalHarmonics16(d.data(), n, sh.data());
  for (int a = 0; a < 16; ++a) {
    for (int b = a; b < 16; ++b) {
      double s = 0.0;
      for (int i = 0; i < n; ++i) s += sh[16 * i + a] * sh[16 * i + b];
      s = s * 4.0 * M_PI / n;
      EXPECT_NEAR(s, a == b ? 1.0 : 0.0, 0.06) << a << "," << b;
    }
  }
}

// ---- MLP --------------------------------------------------------------------------------

MlpShape SkipShape() {
  MlpShape s;
  s.input_dim = 5;
  s.hidden_dim = 12;
  s.num_hidden_layers = 3;
  s.output_dim = 4;
  s.skip_layers = {2};
  return s;
}

// MLP with a fixed dropout mask (one sampled network) and a skip layer: gradients w.r.t. every
// weight and bias and w.r.t. the input. ReLU is piecewise linear; h = 2^-12, tol 1e-3.
TEST(Mlp, GradientWithFixedMaskMatchesFiniteDifferences) {
  for (auto mode : {DropoutMode::FixedPass(99), DropoutMode::PerSample(7), DropoutMode::Off()}) {
    Rng rng(testing::kTestSeed);
    Mlp mlp(SkipShape(), 0.2f, "mlp", 11);
    const int m = 9;
    std::vector<float> x = RandomVector(&rng, m * 5, -1.0f, 1.0f);
    std::vector<float> g = RandomVector(&rng, m * 4, -1.0f, 1.0f);
    const DropoutMasks masks = mlp.Prepare(mode);
    std::vector<std::vector<float>> hidden(3, std::vector<float>(m * 12));
    std::vector<float*> hp = {hidden[0].data(), hidden[1].data(), hidden[2].data()};
    std::vector<float> y(m * 4), dx(m * 5), scratch(2 * m * 12);
    auto loss = [&] {
      mlp.Forward(x.data(), m, masks, 100, hp.data(), y.data());
      return Dot(y, g);
    };
    loss();
    std::vector<float> grads(mlp.params()->values.size(), 0.0f);
    std::vector<const float*> hc = {hp[0], hp[1], hp[2]};
    mlp.Backward(x.data(), m, hc.data(), g.data(), masks.scale, grads.data(), dx.data(),
                 scratch.data());
    std::vector<double> fd, an;
    for (size_t i = 0; i < grads.size(); i += 3) {
      fd.push_back(FiniteDifference(loss, &mlp.params()->values[i], 1.0f / 4096));
      an.push_back(grads[i]);
    }
    EXPECT_LT(RelativeError(fd, an), 1e-3) << "params, mode " << int(mode.kind);
    fd.clear();
    an.clear();
    for (int i = 0; i < m * 5; ++i) {
      fd.push_back(FiniteDifference(loss, &x[i], 1.0f / 4096));
      an.push_back(dx[i]);
    }
    EXPECT_LT(RelativeError(fd, an), 1e-3) << "input, mode " << int(mode.kind);
  }
}

TEST(Mlp, DropoutModes) {
  Mlp mlp(SkipShape(), 0.3f, "mlp", 12);
  Rng rng(testing::kTestSeed);
  const int m = 64;
  std::vector<float> x = RandomVector(&rng, m * 5, -1.0f, 1.0f);
  std::vector<std::vector<float>> hidden(3, std::vector<float>(m * 12));
  std::vector<float*> hp = {hidden[0].data(), hidden[1].data(), hidden[2].data()};
  auto run = [&](const DropoutMode& mode) {
    std::vector<float> y(m * 4);
    mlp.Forward(x.data(), m, mlp.Prepare(mode), 0, hp.data(), y.data());
    return y;
  };
  EXPECT_EQ(run(DropoutMode::Off()), run(DropoutMode::Off()));
  EXPECT_EQ(run(DropoutMode::FixedPass(5)), run(DropoutMode::FixedPass(5)));
  EXPECT_NE(run(DropoutMode::FixedPass(5)), run(DropoutMode::FixedPass(6)));
  EXPECT_NE(run(DropoutMode::FixedPass(5)), run(DropoutMode::Off()));
  EXPECT_EQ(run(DropoutMode::PerSample(1)), run(DropoutMode::PerSample(1)));
  EXPECT_NE(run(DropoutMode::PerSample(1)), run(DropoutMode::PerSample(2)));
  // A fixed pass is one network: identical inputs give identical outputs at every index.
  std::vector<float> same(m * 5);
  for (int i = 0; i < m; ++i)
    for (int k = 0; k < 5; ++k) same[5 * i + k] = x[k];
  std::vector<float> y(m * 4);
  mlp.Forward(same.data(), m, mlp.Prepare(DropoutMode::FixedPass(3)), 0, hp.data(), y.data());
  for (int i = 1; i < m; ++i)
    for (int k = 0; k < 4; ++k) ASSERT_EQ(y[4 * i + k], y[k]);
  // Per-sample masks differ between samples: identical inputs give different outputs.
  mlp.Forward(same.data(), m, mlp.Prepare(DropoutMode::PerSample(3)), 0, hp.data(), y.data());
  int differ = 0;
  for (int i = 1; i < m; ++i) differ += y[4 * i] != y[0];
  EXPECT_GT(differ, m / 2);
  // The kept fraction of hidden units is about 1 − p.
  int kept = 0, active = 0;
  std::vector<float> h0(m * 12);
  std::vector<float> ones(m * 5, 0.5f);
  mlp.Forward(ones.data(), m, mlp.Prepare(DropoutMode::Off()), 0, hp.data(), y.data());
  h0 = hidden[0];
  mlp.Forward(ones.data(), m, mlp.Prepare(DropoutMode::PerSample(9)), 0, hp.data(), y.data());
  for (int i = 0; i < m * 12; ++i) {
    if (h0[i] > 0) {
      ++active;
      kept += hidden[0][i] > 0;
    }
  }
  ASSERT_GT(active, 50);
  EXPECT_NEAR(static_cast<double>(kept) / active, 0.7, 0.12);
}

}  // namespace
}  // namespace plantnerf

namespace plantnerf {
namespace {

// The AVX-512 small-matrix path (every width ≤ 64, no skip) against Eigen and finite
// differences: widths that are not multiples of 16 exercise the masked tails, 37 samples the row
// remainders.
TEST(Mlp, FusedKernelsMatchEigenAndFiniteDifferences) {
  MlpShape s;
  s.input_dim = 19;
  s.hidden_dim = 40;
  s.num_hidden_layers = 2;
  s.output_dim = 3;
  Mlp mlp(s, 0.1f, "mlp", 5);
  if (!mlp.UsesFusedKernels()) GTEST_SKIP() << "kernels not compiled in (no AVX-512)";
  Rng rng(testing::kTestSeed);
  const int m = 37;
  std::vector<float> x = RandomVector(&rng, m * 19, -1.0f, 1.0f);
  std::vector<float> g = RandomVector(&rng, m * 3, -1.0f, 1.0f);
  const DropoutMasks masks = mlp.Prepare(DropoutMode::PerSample(3));
  struct Pass {
    std::vector<std::vector<float>> hidden = std::vector<std::vector<float>>(2, std::vector<float>(m * 40));
    std::vector<float> y = std::vector<float>(m * 3), dx = std::vector<float>(m * 19),
                       dx_part = std::vector<float>(m * 7), grads, grads_from_zero;
  };
  auto run = [&](bool fused) {
    Mlp::SetFusedKernelsEnabled(fused);
    Pass p;
    std::vector<float*> hp = {p.hidden[0].data(), p.hidden[1].data()};
    std::vector<const float*> hc = {hp[0], hp[1]};
    std::vector<float> scratch(2 * m * 40);
    mlp.Forward(x.data(), m, masks, 0, hp.data(), p.y.data());
    p.grads.assign(mlp.params()->values.size(), 0.5f);  // Backward accumulates
    mlp.Backward(x.data(), m, hc.data(), g.data(), masks.scale, p.grads.data(), p.dx.data(),
                 scratch.data());
    std::vector<float> unused(mlp.params()->values.size(), 0.0f);
    mlp.Backward(x.data(), m, hc.data(), g.data(), masks.scale, unused.data(), p.dx_part.data(),
                 scratch.data(), 7);
    p.grads_from_zero = unused;
    Mlp::SetFusedKernelsEnabled(true);
    return p;
  };
  const Pass a = run(true), b = run(false);
  auto max_diff = [](const std::vector<float>& u, const std::vector<float>& v) {
    double d = 0;
    for (size_t i = 0; i < u.size(); ++i) d = std::max(d, std::abs(double(u[i]) - v[i]));
    return d;
  };
  EXPECT_LT(max_diff(a.y, b.y), 1e-5);
  EXPECT_LT(max_diff(a.hidden[1], b.hidden[1]), 1e-5);
  EXPECT_LT(max_diff(a.grads, b.grads), 1e-4);
  EXPECT_LT(max_diff(a.grads_from_zero, b.grads_from_zero), 1e-4);
  EXPECT_LT(max_diff(a.dx, b.dx), 1e-5);
  EXPECT_LT(max_diff(a.dx_part, b.dx_part), 1e-5);
  for (int r = 0; r < m; ++r)
    for (int c = 0; c < 7; ++c) EXPECT_EQ(a.dx_part[r * 7 + c], a.dx[r * 19 + c]);
  // Finite differences on the fused path (the first 8 samples: fewer ReLU kinks within h).
  const int m8 = 8;
  std::vector<std::vector<float>> hidden(2, std::vector<float>(m8 * 40));
  std::vector<float*> hp = {hidden[0].data(), hidden[1].data()};
  std::vector<const float*> hc = {hp[0], hp[1]};
  std::vector<float> y(m8 * 3), dx8(m8 * 19), scratch(2 * m8 * 40);
  std::vector<float> g8(g.begin(), g.begin() + m8 * 3);
  auto loss = [&] {
    mlp.Forward(x.data(), m8, masks, 0, hp.data(), y.data());
    return Dot(y, g8);
  };
  loss();
  std::vector<float> grads8(mlp.params()->values.size(), 0.0f);
  mlp.Backward(x.data(), m8, hc.data(), g8.data(), masks.scale, grads8.data(), dx8.data(),
               scratch.data());
  std::vector<double> fd, an;
  for (size_t i = 0; i < grads8.size(); i += 5) {
    fd.push_back(FiniteDifference(loss, &mlp.params()->values[i], 1.0f / 4096));
    an.push_back(grads8[i]);
  }
  // Float tolerance: float central differences through 2×40 ReLUs give 1.05e-3 (inputs) on the
  // Eigen path too (measured); the agreement with Eigen above (1e-5) is the tight check.
  EXPECT_LT(RelativeError(fd, an), 2e-3);
  fd.clear();
  an.clear();
  for (int i = 0; i < m8 * 19; ++i) {
    fd.push_back(FiniteDifference(loss, &x[i], 1.0f / 4096));
    an.push_back(dx8[i]);
  }
  EXPECT_LT(RelativeError(fd, an), 2e-3);  // same float tolerance as above
}

}  // namespace
}  // namespace plantnerf
