// The dual-head field: config, gradient checks through the whole field (heads, softplus, clamp),
// dropout modes, determinism, extreme inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/field/dual_head_field.h"
#include "core/field/field.h"
#include "core/util/rng.h"
#include "core/util/threads.h"
#include "tests/core/field/gradient_check.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {

using testing::FiniteDifference;
using testing::RelativeError;

Json SmallHashConfig() {
  return Json{{"otype", "HashGridField"},
              {"encoding",
               {{"n_levels", 4},
                {"log2_hashmap_size", 10},
                {"base_resolution", 4},
                {"max_resolution", 32},
                {"init_scale", 0.5}}},
              {"trunk", {{"n_neurons", 16}}},
              {"color_mlp", {{"n_neurons", 16}}},
              {"dropout", 0.2}};
}

Json SmallNerfConfig() {
  return Json{{"otype", "NerfMlpField"},
              {"encoding", {{"n_frequencies", 4}}},
              {"direction_encoding", {{"otype", "Frequency"}, {"n_frequencies", 2}}},
              {"trunk", {{"n_neurons", 16}, {"n_hidden_layers", 4}, {"skip_layers", {2}},
                         {"n_geo_features", 8}}},
              {"color_mlp", {{"n_neurons", 8}}},
              {"density_activation", "softplus"},
              {"dropout", 0.2}};
}

struct Batch {
  std::vector<float> x, d;
  int64_t n = 0;
};

Batch RandomBatch(int64_t n, uint64_t seed) {
  Rng rng(seed);
  Batch b;
  b.n = n;
  b.x.resize(3 * n);
  b.d.resize(3 * n);
  for (int64_t i = 0; i < n; ++i) {
    float v[3], norm = 0;
    for (int a = 0; a < 3; ++a) {
      b.x[3 * i + a] = 0.02f + 0.96f * rng.Uniform();
      v[a] = 2.0f * rng.Uniform() - 1.0f;
      norm += v[a] * v[a];
    }
    norm = std::sqrt(std::max(norm, 1e-6f));
    for (int a = 0; a < 3; ++a) b.d[3 * i + a] = v[a] / norm;
  }
  return b;
}

TEST(FieldConfig, DefaultsBuildAndRoundTrip) {
  for (const char* otype : {"HashGridField", "NerfMlpField"}) {
    auto field = MakeField(Json{{"otype", otype}});
    EXPECT_EQ(field->Type(), otype);
    EXPECT_FLOAT_EQ(field->DropoutProbability(), 0.1f);
    const Json config = field->Config();
    auto again = MakeField(config);
    EXPECT_EQ(again->Config(), config);
    EXPECT_EQ(again->NumParameters(), field->NumParameters());
  }
  // The paper trunk: 63 → 8×256 (skip adds 63 inputs to one layer) → 258; colour 283 → 128 → 3.
  auto nerf = MakeField(Json{{"otype", "NerfMlpField"}});
  const int64_t trunk = (63 * 256 + 256) + 6 * (256 * 256 + 256) + ((256 + 63) * 256 + 256) +
                        (256 * 258 + 258);
  const int64_t color = (283 * 128 + 128) + (128 * 3 + 3);
  EXPECT_EQ(nerf->NumParameters(), trunk + color);
}

TEST(FieldConfig, BadValuesAreUserErrors) {
  EXPECT_THROW(MakeField(Json{{"otype", "Nope"}}), UserError);
  EXPECT_THROW(MakeField(Json{{"otype", "HashGridField"}, {"dropout", 1.5}}), UserError);
  EXPECT_THROW(MakeField(Json{{"otype", "HashGridField"}, {"beta_max", 0.5}}), UserError);
  EXPECT_THROW(MakeField(Json{{"dropout", "high"}}), UserError);
  EXPECT_THROW(MakeField(Json{{"encoding", {{"n_levels", 0}}}}), UserError);
  EXPECT_THROW(MakeField(Json{{"density_activation", "relu"}}), UserError);
  EXPECT_THROW(MakeField(Json::array()), UserError);
}

// Loss = Σ gσ·σ + Σ gc·rgb + Σ gβ·β for random g, differentiated through the whole field with a
// fixed pass mask (FD needs the same network at each evaluation), in float:
//  - per coordinate, 5-point stencil, h = 2^-12, tol 1e-2: the floor here is float rounding of
//    the summed outputs (≈ ε·|L|/h) plus ReLU kinks crossed by the step, not the gradient;
//  - per block along the gradient and 3 random unit directions, central difference with step
//    t = 2^-11 (the actually applied float perturbation is used), error relative to ‖g‖ < 1e-3.
void CheckFieldGradient(const Json& config, bool large_beta_bias, float kStep = 1.0f / 2048) {
  auto field = MakeField(config, 5);
  Batch b = RandomBatch(40, testing::kTestSeed);
  Rng rng(testing::kTestSeed + 3);
  std::vector<float> gs(b.n), gc(3 * b.n), gb(b.n);
  for (auto* v : {&gs, &gc, &gb})
    for (float& g : *v) g = 2.0f * rng.Uniform() - 1.0f;
  auto* dh = dynamic_cast<DualHeadField*>(field.get());
  ASSERT_NE(dh, nullptr);
  if (large_beta_bias) {
    // Push raw β past the clamp for every sample: β = β_max and dβ/draw = 0.
    auto& p = dh->trunk().params()->values;
    const int out = dh->trunk().shape().output_dim;
    p[p.size() - out + 1] = 5.0f;
  }
  const DropoutMode mode = DropoutMode::FixedPass(42);
  auto ws = field->MakeWorkspace();
  FieldOutput out;
  auto loss = [&] {
    field->Forward(b.x.data(), b.d.data(), b.n, mode, &out, ws.get());
    double s = 0.0;
    for (int64_t i = 0; i < b.n; ++i) {
      s += double(gs[i]) * out.sigma[i] + double(gb[i]) * out.beta[i];
      for (int k = 0; k < 3; ++k) s += double(gc[3 * i + k]) * out.rgb[3 * i + k];
    }
    return s;
  };
  loss();
  if (large_beta_bias) {
    for (float beta : out.beta) ASSERT_FLOAT_EQ(beta, 0.25f);
  }
  field->ZeroGrad();
  field->Backward(gs.data(), gc.data(), gb.data(), ws.get());
  for (ParameterBlock* block : field->Parameters()) {
    // Single coordinates (rows touched by the batch for the table) …
    std::vector<double> fd, an;
    std::vector<size_t> indices;
    if (block->sparse) {
      for (size_t k = 0; k < block->touched_rows.size(); k += 3)
        indices.push_back(size_t(block->touched_rows[k]) * block->row_size);
    } else {
      for (size_t i = 0; i < block->values.size();
           i += std::max<size_t>(1, block->values.size() / 150))
        indices.push_back(i);
    }
    ASSERT_GT(indices.size(), 10u) << block->name;
    for (size_t i : indices) {
      fd.push_back(FiniteDifference(loss, &block->values[i], 1.0f / 4096));
      an.push_back(block->grads[i]);
    }
    EXPECT_LT(RelativeError(fd, an), 1e-2) << config["otype"] << " " << block->name;
    // … and the whole block along the gradient and along random directions (tol 1e-3).
    const std::vector<float> g = block->grads;
    std::vector<std::vector<double>> directions;
    double norm = 0.0;
    for (float v : g) norm += double(v) * v;
    ASSERT_GT(norm, 0.0) << block->name;
    directions.emplace_back(g.begin(), g.end());
    for (double& v : directions.back()) v /= std::sqrt(norm);
    for (int k = 0; k < 3; ++k) {
      std::vector<double> v(g.size());
      double n2 = 0.0;
      for (double& c : v) c = rng.Normal(), n2 += c * c;
      for (double& c : v) c /= std::sqrt(n2);
      directions.push_back(v);
    }
    for (const auto& v : directions)
      EXPECT_LT(testing::DirectionalError(loss, &block->values, g, v, kStep), 1e-3)
          << config["otype"] << " " << block->name;
  }
}

TEST(DualHeadField, HashGridFieldGradientMatchesFiniteDifferences) {
  CheckFieldGradient(SmallHashConfig(), false);
}

TEST(DualHeadField, NerfMlpFieldGradientMatchesFiniteDifferences) {
  CheckFieldGradient(SmallNerfConfig(), false);
}

TEST(DualHeadField, BetaClampHasZeroGradientPastTheClamp) {
  CheckFieldGradient(SmallHashConfig(), true);
}

TEST(DualHeadField, OutputRangesAndHeads) {
  auto field = MakeField(SmallHashConfig(), 6);
  Batch b = RandomBatch(500, 1);
  auto ws = field->MakeWorkspace();
  FieldOutput out;
  field->Forward(b.x.data(), b.d.data(), b.n, DropoutMode::Off(), &out, ws.get());
  for (int64_t i = 0; i < b.n; ++i) {
    EXPECT_GE(out.sigma[i], 0.0f);
    EXPECT_GE(out.beta[i], 1e-3f);
    EXPECT_LE(out.beta[i], 0.25f);
    for (int k = 0; k < 3; ++k) {
      EXPECT_GT(out.rgb[3 * i + k], 0.0f);
      EXPECT_LT(out.rgb[3 * i + k], 1.0f);
    }
  }
  // DensityOnly and DensityAndBeta agree with the full forward.
  std::vector<float> sigma(b.n), sigma2(b.n), beta(b.n);
  field->DensityOnly(b.x.data(), b.n, sigma.data());
  field->DensityAndBeta(b.x.data(), b.n, DropoutMode::Off(), sigma2.data(), beta.data());
  EXPECT_EQ(sigma, out.sigma);
  EXPECT_EQ(sigma2, out.sigma);
  EXPECT_EQ(beta, out.beta);
}

TEST(DualHeadField, DropoutModesAndDeterminism) {
  auto field = MakeField(SmallHashConfig(), 7);
  Batch b = RandomBatch(700, 2);
  auto ws = field->MakeWorkspace();
  auto run = [&](const DropoutMode& mode) {
    FieldOutput out;
    field->Forward(b.x.data(), b.d.data(), b.n, mode, &out, ws.get());
    return out.rgb;
  };
  EXPECT_EQ(run(DropoutMode::Off()), run(DropoutMode::Off()));
  EXPECT_EQ(run(DropoutMode::FixedPass(1)), run(DropoutMode::FixedPass(1)));
  EXPECT_NE(run(DropoutMode::FixedPass(1)), run(DropoutMode::FixedPass(2)));
  EXPECT_NE(run(DropoutMode::PerSample(1)), run(DropoutMode::PerSample(2)));
  // Outputs do not depend on the thread count (forward has no reductions).
  ThreadPool pool(2);
  const auto serial = run(DropoutMode::PerSample(3));
  field->SetThreadPool(&pool);
  EXPECT_EQ(run(DropoutMode::PerSample(3)), serial);
  EXPECT_EQ(run(DropoutMode::FixedPass(4)), run(DropoutMode::FixedPass(4)));
  field->SetThreadPool(nullptr);
  // p = 0: every mode is the deterministic network.
  Json config = SmallHashConfig();
  config["dropout"] = 0.0;
  auto plain = MakeField(config, 7);
  auto ws2 = plain->MakeWorkspace();
  FieldOutput a, c;
  plain->Forward(b.x.data(), b.d.data(), b.n, DropoutMode::Off(), &a, ws2.get());
  plain->Forward(b.x.data(), b.d.data(), b.n, DropoutMode::FixedPass(9), &c, ws2.get());
  EXPECT_EQ(a.rgb, c.rgb);
}

// Two fields from the same seed, the same batch and the same thread count: bitwise identical
// gradients. A different thread count changes only the reduction order (tiny differences).
TEST(DualHeadField, SameSeedAndThreadsGiveBitwiseIdenticalGradients) {
  for (const Json& config : {SmallHashConfig(), SmallNerfConfig()}) {
    Batch b = RandomBatch(5000, 3);
    std::vector<float> gs(b.n, 0.1f), gc(3 * b.n, -0.2f), gb(b.n, 0.3f);
    auto grads = [&](int threads) {
      ThreadPool pool(threads);
      auto field = MakeField(config, 8);
      field->SetThreadPool(&pool);
      auto ws = field->MakeWorkspace();
      FieldOutput out;
      for (int step = 0; step < 2; ++step) {  // two accumulations, as with gradient accumulation
        field->Forward(b.x.data(), b.d.data(), b.n, DropoutMode::PerSample(11 + step), &out,
                       ws.get());
        field->Backward(gs.data(), gc.data(), gb.data(), ws.get());
      }
      std::vector<std::vector<float>> g;
      for (auto* block : field->Parameters()) g.push_back(block->grads);
      return g;
    };
    const auto a = grads(2), b2 = grads(2), serial = grads(1);
    ASSERT_EQ(a.size(), b2.size());
    for (size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k], b2[k]) << "block " << k;
    ASSERT_EQ(a.size(), serial.size());
    for (size_t k = 0; k < a.size(); ++k) {
      double diff = 0, norm = 0;
      for (size_t i = 0; i < a[k].size(); ++i) {
        diff += std::abs(a[k][i] - serial[k][i]);
        norm += std::abs(serial[k][i]);
      }
      EXPECT_LT(diff, 1e-4 * norm + 1e-12) << k;
    }
  }
}

TEST(DualHeadField, ExtremeInputsGiveFiniteOutputsAndGradients) {
  for (const Json& config : {SmallHashConfig(), SmallNerfConfig()}) {
    auto field = MakeField(config, 9);
    const float big = 1e30f;
    std::vector<float> x = {big, -big, NAN, INFINITY, -INFINITY, 0.5f, 0, 0, 0, 1, 1, 1};
    std::vector<float> d = {1, 0, 0, NAN, 0, 0, 0, 0, 0, big, big, big};
    auto ws = field->MakeWorkspace();
    FieldOutput out;
    field->Forward(x.data(), d.data(), 4, DropoutMode::PerSample(1), &out, ws.get());
    for (float v : out.sigma) EXPECT_TRUE(std::isfinite(v));
    for (float v : out.beta) EXPECT_TRUE(std::isfinite(v));
    for (float v : out.rgb) EXPECT_TRUE(std::isfinite(v));
    std::vector<float> gs(4, 1.0f), gc(12, 1.0f), gb(4, 1.0f);
    field->ZeroGrad();
    field->Backward(gs.data(), gc.data(), gb.data(), ws.get());
    for (auto* block : field->Parameters())
      for (float g : block->grads) ASSERT_FALSE(std::isnan(g)) << block->name;
  }
}

TEST(DualHeadField, FrequencyAnnealingChangesOutputs) {
  Json config = SmallHashConfig();
  config["annealing_min_levels"] = 1;
  auto field = MakeField(config, 10);
  auto* dh = dynamic_cast<DualHeadField*>(field.get());
  Batch b = RandomBatch(64, 4);
  auto ws = field->MakeWorkspace();
  FieldOutput full, annealed;
  field->Forward(b.x.data(), b.d.data(), b.n, DropoutMode::Off(), &full, ws.get());
  field->SetFrequencyAnnealing(0.0f);
  EXPECT_EQ(dh->hash_grid()->LevelWeight(3), 0.0f);
  field->Forward(b.x.data(), b.d.data(), b.n, DropoutMode::Off(), &annealed, ws.get());
  EXPECT_NE(full.rgb, annealed.rgb);
  field->SetFrequencyAnnealing(1.0f);
  field->Forward(b.x.data(), b.d.data(), b.n, DropoutMode::Off(), &annealed, ws.get());
  EXPECT_EQ(full.rgb, annealed.rgb);
}

// The multi-pass evaluator (encode once, run the heads per pass) gives exactly Forward()'s
// numbers for every pass, both backbones, with and without a thread pool, including NaN
// positions and zero directions.
TEST(DualHeadField, MultiPassEvaluatorMatchesForward) {
  for (const Json& config : {SmallHashConfig(), SmallNerfConfig()}) {
    auto field = MakeField(config, 11);
    Batch b = RandomBatch(1300, 3);
    b.x[0] = std::nanf("");
    b.d[3] = b.d[4] = b.d[5] = 0.0f;
    ThreadPool pool(2);
    for (ThreadPool* p : {static_cast<ThreadPool*>(nullptr), &pool}) {
      field->SetThreadPool(p);
      auto evaluator = field->MakeMultiPassEvaluator(p);
      ASSERT_NE(evaluator, nullptr);
      evaluator->Encode(b.x.data(), b.d.data(), b.n);
      auto ws = field->MakeWorkspace();
      for (uint64_t seed : {1u, 2u, 3u}) {
        FieldOutput want, got;
        field->Forward(b.x.data(), b.d.data(), b.n, DropoutMode::FixedPass(seed), &want, ws.get());
        evaluator->RunPass(DropoutMode::FixedPass(seed), &got);
        EXPECT_EQ(got.sigma, want.sigma) << config.dump();
        EXPECT_EQ(got.rgb, want.rgb) << config.dump();
        EXPECT_EQ(got.beta, want.beta) << config.dump();
      }
      field->SetThreadPool(nullptr);
    }
  }
}

}  // namespace
}  // namespace plantnerf
