// K-pass MC-Dropout inference: the estimator on a hand-made field with a known per-pass colour,
// p = 0 ⇒ U_ep = 0, dropout ⇒ U_ep > 0, reproducibility, U_total = U_ep + U_al exactly, K < 2
// rejected, rays that miss the scene, and the shared-encoding path against the generic one.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "core/field/dual_head_field.h"
#include "core/field/field.h"
#include "core/model/ray_renderer.h"
#include "core/uncertainty/mc_dropout.h"
#include "core/util/check.h"
#include "core/util/rng.h"
#include "core/util/threads.h"
#include "tests/testing.h"

namespace plantnerf::uncertainty {
namespace {

// A field whose colour is one number per pass: every sample of a FixedPass(seed) pass has colour
// (u, u, u) with u = Uniform(seed), an opaque density and β = 0.01. Off mode gives u = 0.5.
class PassColorField : public Field {
 public:
  std::string Type() const override { return "PassColorField"; }
  std::unique_ptr<FieldWorkspace> MakeWorkspace() const override {
    return std::make_unique<FieldWorkspace>();
  }
  static float PassColor(const DropoutMode& mode) {
    if (mode.kind != DropoutMode::Kind::kFixedPass) return 0.5f;
    Rng rng(mode.seed);
    return static_cast<float>(rng.Uniform());
  }
  void Forward(const float*, const float*, int64_t n, const DropoutMode& dropout, FieldOutput* out,
               FieldWorkspace*) override {
    out->Resize(n);
    const float u = PassColor(dropout);
    for (int64_t i = 0; i < n; ++i) {
      out->sigma[i] = 1e7f;
      out->beta[i] = 0.01f;
      for (int c = 0; c < 3; ++c) out->rgb[3 * i + c] = u;
    }
  }
  void Backward(const float*, const float*, const float*, FieldWorkspace*) override {}
  void DensityOnly(const float*, int64_t n, float* sigma) const override {
    for (int64_t i = 0; i < n; ++i) sigma[i] = 1e7f;
  }
  void DensityAndBeta(const float*, int64_t n, const DropoutMode&, float* sigma,
                      float* beta) const override {
    for (int64_t i = 0; i < n; ++i) {
      sigma[i] = 1e7f;
      if (beta) beta[i] = 0.01f;
    }
  }
  std::vector<ParameterBlock*> Parameters() override { return {}; }
  void ZeroGrad() override {}
  Json Config() const override { return Json{{"otype", "PassColorField"}}; }
  float DropoutProbability() const override { return 0.5f; }
  void SetFrequencyAnnealing(float) override {}
  void SetThreadPool(ThreadPool*) override {}
};

// Rays from below the unit box looking up (+z) through a small grid, all hitting the box.
void MakeRays(int side, std::vector<float>* o, std::vector<float>* d) {
  o->clear();
  d->clear();
  for (int j = 0; j < side; ++j) {
    for (int i = 0; i < side; ++i) {
      const float x = 0.2f + 0.6f * (i + 0.5f) / side, y = 0.2f + 0.6f * (j + 0.5f) / side;
      o->insert(o->end(), {x, y, -0.5f});
      const float dx = 0.05f * (i - side / 2) / side, dy = 0.05f * (j - side / 2) / side;
      const float norm = std::sqrt(dx * dx + dy * dy + 1.0f);
      d->insert(d->end(), {dx / norm, dy / norm, 1.0f / norm});
    }
  }
}

model::ModelView MakeView(Field* field) {
  model::ModelView v;
  v.field = field;
  v.grid = nullptr;  // every cell occupied
  v.box.min_in_world = Eigen::Vector3f::Zero();
  v.box.scale = 1.0f;
  v.sampling.march.step_size = 1.7320508f / 96.0f;
  v.beta_min = 1e-3f;
  v.background[0] = 0.2f;
  v.background[1] = 0.4f;
  v.background[2] = 0.6f;
  return v;
}

std::unique_ptr<Field> SmallHashField(double dropout) {
  Json cfg = {{"otype", "HashGridField"},
              {"dropout", dropout},
              {"encoding", {{"n_levels", 4}, {"log2_hashmap_size", 12}, {"max_resolution", 64}}},
              {"trunk", {{"n_neurons", 32}}},
              {"color_mlp", {{"n_neurons", 32}}}};
  return MakeField(cfg, testing::kTestSeed);
}

float MaxAbsDiff(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  float m = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

TEST(McDropout, DefaultOptionsValid) {
  McDropoutOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  EXPECT_EQ(o.passes, 20);
}

TEST(McDropout, EstimatorMatchesSampleVarianceOfPassColours) {
  PassColorField field;
  const model::ModelView view = MakeView(&field);
  std::vector<float> o, d;
  MakeRays(4, &o, &d);
  McDropoutOptions options;
  options.passes = 7;
  UncertaintyRays u;
  const McDropoutSummary s = RenderUncertainty(view, o.data(), d.data(), 16, options, &u);
  EXPECT_FALSE(s.shared_encoding);
  // Expected: per-pass colour u_k (the ray is opaque at its first sample).
  double mean = 0, m2 = 0;
  std::vector<double> c(options.passes);
  for (int k = 0; k < options.passes; ++k) {
    c[k] = PassColorField::PassColor(DropoutMode::FixedPass(DeriveSeed(options.seed, k)));
    mean += c[k] / options.passes;
  }
  for (double x : c) m2 += (x - mean) * (x - mean);
  // Every channel carries the same colour, so the per-channel variance is that of one channel.
  const double expected_ep = m2 / (options.passes - 1);
  ASSERT_GT(expected_ep, 1e-4);
  for (int r = 0; r < 16; ++r) {
    EXPECT_NEAR(u.rgb[3 * r], mean, 1e-5);
    EXPECT_NEAR(u.u_ep[r], expected_ep, 1e-5 * expected_ep + 1e-7);
    EXPECT_NEAR(u.u_al[r], 0.01 + 1e-3, 1e-5);  // composited β + β_min
    EXPECT_NEAR(u.opacity[r], 1.0, 1e-5);
    EXPECT_EQ(u.u_total[r], u.u_ep[r] + u.u_al[r]);
  }
}

TEST(McDropout, FewerThanTwoPassesRejected) {
  PassColorField field;
  const model::ModelView view = MakeView(&field);
  std::vector<float> o, d;
  MakeRays(2, &o, &d);
  UncertaintyRays u;
  for (int k : {1, 0, -3}) {
    McDropoutOptions options;
    options.passes = k;
    std::string error;
    EXPECT_FALSE(options.IsValid(&error));
    EXPECT_NE(error.find("at least 2 passes"), std::string::npos) << error;
    EXPECT_THROW(RenderUncertainty(view, o.data(), d.data(), 4, options, &u), UserError);
  }
}

TEST(McDropout, NoDropoutGivesZeroEpistemic) {
  auto field = SmallHashField(0.0);
  const model::ModelView view = MakeView(field.get());
  std::vector<float> o, d;
  MakeRays(8, &o, &d);
  McDropoutOptions options;
  options.passes = 5;
  for (bool share : {true, false}) {
    options.share_encoding = share;
    UncertaintyRays u;
    const McDropoutSummary s = RenderUncertainty(view, o.data(), d.data(), 64, options, &u);
    EXPECT_EQ(s.shared_encoding, share);
    for (float x : u.u_ep) EXPECT_EQ(x, 0.0f);
    // The mean colour is the deterministic render.
    model::RenderResult r;
    model::RenderRays(view, o.data(), d.data(), 64, DropoutMode::Off(), &r);
    EXPECT_LT(MaxAbsDiff(u.rgb, r.rgb), 1e-5f);
    EXPECT_LT(MaxAbsDiff(u.u_al, r.u_al), 1e-6f);
  }
}

TEST(McDropout, DropoutGivesPositiveEpistemicAndIsReproducible) {
  auto field = SmallHashField(0.2);
  const model::ModelView view = MakeView(field.get());
  std::vector<float> o, d;
  MakeRays(8, &o, &d);
  McDropoutOptions options;
  options.passes = 6;
  ThreadPool pool(2);
  UncertaintyRays a, b, c;
  RenderUncertainty(view, o.data(), d.data(), 64, options, &a, &pool);
  RenderUncertainty(view, o.data(), d.data(), 64, options, &b, &pool);
  options.seed += 1;
  RenderUncertainty(view, o.data(), d.data(), 64, options, &c, &pool);
  float max_ep = 0;
  for (int r = 0; r < 64; ++r) {
    max_ep = std::max(max_ep, a.u_ep[r]);
    EXPECT_TRUE(std::isfinite(a.u_ep[r]) && a.u_ep[r] >= 0.0f);
    EXPECT_EQ(a.u_total[r], a.u_ep[r] + a.u_al[r]);  // exactly
  }
  EXPECT_GT(max_ep, 1e-6f);
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_EQ(a.u_ep, b.u_ep);
  EXPECT_EQ(a.u_al, b.u_al);
  EXPECT_EQ(a.depth, b.depth);
  EXPECT_NE(a.u_ep, c.u_ep);
}

TEST(McDropout, SharedEncodingMatchesGenericPath) {
  auto field = SmallHashField(0.1);
  const model::ModelView view = MakeView(field.get());
  std::vector<float> o, d;
  MakeRays(12, &o, &d);
  const int64_t n = 144;
  McDropoutOptions options;
  options.passes = 4;
  options.tile_rays = 50;  // several tiles, one partial
  ThreadPool pool(2);
  UncertaintyRays fast, slow;
  options.share_encoding = true;
  EXPECT_TRUE(RenderUncertainty(view, o.data(), d.data(), n, options, &fast, &pool).shared_encoding);
  options.share_encoding = false;
  EXPECT_FALSE(RenderUncertainty(view, o.data(), d.data(), n, options, &slow, &pool).shared_encoding);
  EXPECT_LT(MaxAbsDiff(fast.rgb, slow.rgb), 1e-5f);
  EXPECT_LT(MaxAbsDiff(fast.u_al, slow.u_al), 1e-6f);
  EXPECT_LT(MaxAbsDiff(fast.u_ep, slow.u_ep), 1e-6f);
  EXPECT_LT(MaxAbsDiff(fast.opacity, slow.opacity), 1e-5f);
  EXPECT_LT(MaxAbsDiff(fast.depth, slow.depth), 1e-4f);
}

TEST(McDropout, RaysThatMissGiveBackgroundAndZeroEpistemic) {
  auto field = SmallHashField(0.3);
  const model::ModelView view = MakeView(field.get());
  // Origins beside the box, pointing away from it.
  std::vector<float> o, d;
  for (int i = 0; i < 10; ++i) {
    o.insert(o.end(), {-1.0f, 0.1f * i, 0.5f});
    d.insert(d.end(), {-1.0f, 0.0f, 0.0f});
  }
  McDropoutOptions options;
  options.passes = 3;
  for (bool share : {true, false}) {
    options.share_encoding = share;
    UncertaintyRays u;
    const McDropoutSummary s = RenderUncertainty(view, o.data(), d.data(), 10, options, &u);
    EXPECT_EQ(s.samples, 0);
    for (int r = 0; r < 10; ++r) {
      for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(u.rgb[3 * r + c], view.background[c]);
      EXPECT_EQ(u.u_ep[r], 0.0f);
      EXPECT_TRUE(std::isfinite(u.u_al[r]));
      EXPECT_NEAR(u.u_al[r], view.beta_min, 1e-7);
      EXPECT_EQ(u.opacity[r], 0.0f);
      EXPECT_EQ(u.depth[r], 0.0f);
      EXPECT_EQ(u.u_total[r], u.u_ep[r] + u.u_al[r]);
    }
  }
  // No rays at all is fine too.
  UncertaintyRays empty;
  RenderUncertainty(view, o.data(), d.data(), 0, options, &empty);
  EXPECT_EQ(empty.size(), 0);
}

}  // namespace
}  // namespace plantnerf::uncertainty
