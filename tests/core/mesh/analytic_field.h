// A hand-made Field for mesh and guidance tests: a "plant" ball whose colour is fixed and a
// "floater" ball whose colour changes with the dropout pass seed (its MC passes disagree, so its
// epistemic uncertainty is high). No training, no parameters.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "core/field/field.h"
#include "core/util/rng.h"

namespace plantnerf::testing {

class AnalyticField : public Field {
 public:
  Eigen::Vector3f plant_center{0.4f, 0.5f, 0.5f};
  float plant_radius = 0.15f;
  Eigen::Vector3f floater_center{0.78f, 0.5f, 0.5f};
  float floater_radius = 0.1f;
  float peak_density = 200.0f;
  float beta = 0.01f;

  std::string Type() const override { return "AnalyticField"; }
  std::unique_ptr<FieldWorkspace> MakeWorkspace() const override {
    return std::make_unique<FieldWorkspace>();
  }
  float Density(const float* x) const {
    const Eigen::Vector3f p(x[0], x[1], x[2]);
    auto ball = [&](const Eigen::Vector3f& c, float r) {
      return std::clamp(((r - (p - c).norm()) / 0.02f) + 0.5f, 0.0f, 1.0f);
    };
    return peak_density * std::max(ball(plant_center, plant_radius), ball(floater_center, floater_radius));
  }
  bool InFloater(const float* x) const {
    const Eigen::Vector3f p(x[0], x[1], x[2]);
    return (p - floater_center).norm() - floater_radius < (p - plant_center).norm() - plant_radius;
  }
  void Forward(const float* positions, const float*, int64_t n, const DropoutMode& dropout,
               FieldOutput* out, FieldWorkspace*) override {
    out->Resize(n);
    Rng rng(dropout.kind == DropoutMode::Kind::kFixedPass ? dropout.seed : 12345);
    const Eigen::Vector3f pass_color(rng.Uniform(), rng.Uniform(), rng.Uniform());
    for (int64_t i = 0; i < n; ++i) {
      out->sigma[i] = Density(positions + 3 * i);
      const Eigen::Vector3f c = InFloater(positions + 3 * i)
                                    ? (dropout.kind == DropoutMode::Kind::kOff ? Eigen::Vector3f(0.5f, 0.5f, 0.5f) : pass_color)
                                    : Eigen::Vector3f(0.2f, 0.7f, 0.2f);
      for (int k = 0; k < 3; ++k) out->rgb[3 * i + k] = c[k];
      out->beta[i] = beta;
    }
  }
  void Backward(const float*, const float*, const float*, FieldWorkspace*) override {}
  void DensityOnly(const float* positions, int64_t n, float* sigma) const override {
    for (int64_t i = 0; i < n; ++i) sigma[i] = Density(positions + 3 * i);
  }
  void DensityAndBeta(const float* positions, int64_t n, const DropoutMode&, float* sigma,
                      float* b) const override {
    for (int64_t i = 0; i < n; ++i) {
      sigma[i] = Density(positions + 3 * i);
      if (b) b[i] = beta;
    }
  }
  std::vector<ParameterBlock*> Parameters() override { return {}; }
  void ZeroGrad() override {}
  Json Config() const override { return {{"otype", "AnalyticField"}}; }
  float DropoutProbability() const override { return 0.1f; }
  void SetFrequencyAnnealing(float) override {}
  void SetThreadPool(ThreadPool*) override {}
};

}  // namespace plantnerf::testing
