#include "core/train/adam.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/util/rng.h"
#include "tests/testing.h"

namespace plantnerf::train {
namespace {

ParamView View(std::vector<float>* values, const std::vector<float>& grads, bool sparse = false,
               int row_size = 1, std::span<const uint32_t> rows = {}) {
  ParamView v;
  v.name = "p";
  v.values = values->data();
  v.grads = grads.data();
  v.size = values->size();
  v.sparse = sparse;
  v.row_size = row_size;
  v.touched_rows = rows;
  return v;
}

TEST(Adam, DefaultsAreValid) {
  std::string error;
  EXPECT_TRUE(AdamOptions().IsValid(&error)) << error;
  EXPECT_TRUE(LrSchedule().IsValid(&error)) << error;
  AdamOptions bad;
  bad.beta2 = 1.0;
  EXPECT_FALSE(bad.IsValid(&error));
}

TEST(Adam, MatchesHandComputedReference) {
  // Two steps on one parameter, computed by hand in double (PyTorch's Adam formula, ε outside
  // the square root): p0 = 1, g1 = 0.5, g2 = −0.25, lr = 0.1, β1 = 0.9, β2 = 0.999, ε = 1e-8.
  AdamOptions o;
  o.beta2 = 0.999;
  o.epsilon = 1e-8;
  Adam adam(o);
  std::vector<float> p = {1.0f};
  std::vector<float> g = {0.5f};
  adam.Step(std::vector<ParamView>{View(&p, g)}, 0.1);
  // m = 0.05, v = 0.00025; m̂ = 0.5, v̂ = 0.25 → p = 1 − 0.1 · 0.5 / 0.5 = 0.9.
  EXPECT_NEAR(p[0], 0.9, 1e-6);
  g[0] = -0.25f;
  adam.Step(std::vector<ParamView>{View(&p, g)}, 0.1);
  const double m = 0.9 * 0.05 + 0.1 * -0.25;            // 0.02
  const double v = 0.999 * 0.00025 + 0.001 * 0.0625;    // 0.00031225
  const double mh = m / (1 - 0.81), vh = v / (1 - 0.998001);
  EXPECT_NEAR(p[0], 0.9 - 0.1 * mh / (std::sqrt(vh) + 1e-8), 1e-6);
  EXPECT_EQ(adam.step(), 2);
}

TEST(Adam, DecoupledAndL2WeightDecay) {
  AdamOptions o;
  o.weight_decay = 0.1;
  o.decoupled_weight_decay = true;
  Adam adamw(o);
  std::vector<float> p = {2.0f}, g = {0.0f};
  adamw.Step(std::vector<ParamView>{View(&p, g)}, 0.5);
  EXPECT_NEAR(p[0], 2.0 - 0.5 * 0.1 * 2.0, 1e-6);  // zero gradient: only the decay acts
  o.decoupled_weight_decay = false;
  Adam adam_l2(o);
  std::vector<float> q = {2.0f};
  adam_l2.Step(std::vector<ParamView>{View(&q, g)}, 0.5);
  EXPECT_NEAR(q[0], 2.0 - 0.5, 1e-5);  // g = λp = 0.2 → normalised step of exactly lr
}

TEST(Adam, SparseEqualsDenseWhenAllRowsAreTouched) {
  Rng rng(testing::kTestSeed);
  const int rows = 300, row_size = 2;
  std::vector<float> a(rows * row_size), g(rows * row_size);
  for (auto& x : a) x = static_cast<float>(rng.Normal());
  std::vector<float> b = a;
  std::vector<uint32_t> all(rows);
  for (int r = 0; r < rows; ++r) all[r] = r;
  Adam dense({}), sparse({});
  for (int step = 0; step < 5; ++step) {
    for (auto& x : g) x = static_cast<float>(rng.Normal());
    dense.Step(std::vector<ParamView>{View(&a, g)}, 1e-2);
    sparse.Step(std::vector<ParamView>{View(&b, g, true, row_size, all)}, 1e-2);
  }
  EXPECT_EQ(a, b);  // bit for bit
}

TEST(Adam, SparseLeavesUntouchedRowsAndTheirMomentsAlone) {
  const int rows = 4, row_size = 2;
  std::vector<float> p(rows * row_size, 1.0f), g(rows * row_size, 0.3f);
  const std::vector<uint32_t> touched = {1, 3};
  Adam adam({});
  adam.Step(std::vector<ParamView>{View(&p, g, true, row_size, touched)}, 0.1);
  for (int r = 0; r < rows; ++r) {
    for (int j = 0; j < row_size; ++j) {
      const bool updated = r == 1 || r == 3;
      EXPECT_EQ(p[r * row_size + j] != 1.0f, updated) << r;
      EXPECT_EQ(adam.first_moments()[0][r * row_size + j] != 0.0f, updated) << r;
    }
  }
  // A dense run on the touched rows alone gives the same values there.
  std::vector<float> q(2, 1.0f), gq(2, 0.3f);
  Adam dense({});
  dense.Step(std::vector<ParamView>{View(&q, gq)}, 0.1);
  EXPECT_EQ(p[2], q[0]);
}

TEST(Adam, ResultDoesNotDependOnThreadCount) {
  Rng rng(testing::kTestSeed);
  std::vector<float> a(200000), g(200000);
  for (auto& x : a) x = static_cast<float>(rng.Normal());
  for (auto& x : g) x = static_cast<float>(rng.Normal());
  std::vector<float> b = a;
  ThreadPool pool(2);
  Adam one({}), two({});
  one.Step(std::vector<ParamView>{View(&a, g)}, 1e-2, nullptr);
  two.Step(std::vector<ParamView>{View(&b, g)}, 1e-2, &pool);
  EXPECT_EQ(a, b);
}

TEST(Adam, SetStateRestoresTheTrajectory) {
  std::vector<float> a = {1.0f, -1.0f}, g = {0.2f, 0.7f};
  Adam first({});
  first.Step(std::vector<ParamView>{View(&a, g)}, 0.05);
  std::vector<float> b = a;
  Adam second({});
  second.SetState(first.step(), first.first_moments(), first.second_moments());
  first.Step(std::vector<ParamView>{View(&a, g)}, 0.05);
  second.Step(std::vector<ParamView>{View(&b, g)}, 0.05);
  EXPECT_EQ(a, b);
}

TEST(LrSchedule, WarmupThenExponentialAndCosineDecay) {
  LrSchedule s;
  s.base = 1.0;
  s.warmup_steps = 10;
  s.warmup_start_factor = 0.1;
  s.decay = LrDecay::kExponential;
  s.decay_start = 10;
  s.decay_end = 110;
  s.final_factor = 0.01;
  EXPECT_NEAR(s.At(0), 0.1, 1e-12);
  EXPECT_NEAR(s.At(5), 0.55, 1e-12);
  EXPECT_NEAR(s.At(10), 1.0, 1e-12);
  EXPECT_NEAR(s.At(60), 0.1, 1e-12);   // halfway in log space
  EXPECT_NEAR(s.At(110), 0.01, 1e-12);
  EXPECT_NEAR(s.At(1000), 0.01, 1e-12);
  s.decay = LrDecay::kCosine;
  EXPECT_NEAR(s.At(60), 0.01 + 0.99 * 0.5, 1e-12);
  EXPECT_NEAR(s.At(110), 0.01, 1e-12);
  s.decay = LrDecay::kConstant;
  EXPECT_NEAR(s.At(100), 1.0, 1e-12);
  LrDecay d;
  EXPECT_TRUE(LrDecayFromName("cosine", &d));
  EXPECT_EQ(d, LrDecay::kCosine);
  EXPECT_FALSE(LrDecayFromName("step", &d));
}

}  // namespace
}  // namespace plantnerf::train
