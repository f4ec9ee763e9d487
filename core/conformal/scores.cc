#include "core/conformal/scores.h"

#include <cmath>

#include "core/util/check.h"

namespace plantnerf::conformal {

std::string_view UncertaintySourceName(UncertaintySource source) {
  switch (source) {
    case UncertaintySource::kTotal:
      return "total";
    case UncertaintySource::kAleatoric:
      return "aleatoric";
    case UncertaintySource::kEpistemic:
      return "epistemic";
  }
  return "total";
}

UncertaintySource ParseUncertaintySource(std::string_view name, const std::string& where) {
  if (name == "total") return UncertaintySource::kTotal;
  if (name == "aleatoric") return UncertaintySource::kAleatoric;
  if (name == "epistemic") return UncertaintySource::kEpistemic;
  throw UserError(where, "unknown uncertainty source", std::string(name),
                  "\"total\", \"aleatoric\" or \"epistemic\"");
}

void ValidateEpsilon(double epsilon, const std::string& where) {
  if (!std::isfinite(epsilon) || epsilon <= 0.0 || epsilon > 1.0) {
    throw UserError(where, "invalid epsilon (the stabiliser of Eq. 6)", fmt::format("{}", epsilon),
                    "a finite number in (0, 1], e.g. 1e-6");
  }
}

namespace {

void RequireSize(size_t got, size_t expected, const std::string& where, const char* what) {
  if (got != expected) {
    throw UserError(where, fmt::format("{} has the wrong number of values", what),
                    fmt::format("{}", got), fmt::format("{}", expected));
  }
}

void RequireNonNegativeFinite(std::span<const float> values, const std::string& where,
                              const char* what) {
  for (size_t i = 0; i < values.size(); ++i) {
    const float v = values[i];
    if (!std::isfinite(v) || v < 0.0f) {
      throw UserError(where, fmt::format("{}[{}] is not a finite non-negative number", what, i),
                      fmt::format("{}", v), "a finite value >= 0");
    }
  }
}

}  // namespace

std::vector<float> ColorErrors(std::span<const float> pred_rgb, std::span<const float> true_rgb,
                               const std::string& where) {
  RequireSize(true_rgb.size(), pred_rgb.size(), where, "true rgb");
  if (pred_rgb.size() % 3 != 0) {
    throw UserError(where, "rgb array length is not a multiple of 3",
                    fmt::format("{}", pred_rgb.size()), "3 floats per ray");
  }
  const size_t n = pred_rgb.size() / 3;
  std::vector<float> errors(n);
  for (size_t j = 0; j < n; ++j) {
    double sum = 0.0;
    for (int c = 0; c < 3; ++c) {
      const float p = pred_rgb[3 * j + c];
      const float t = true_rgb[3 * j + c];
      if (!std::isfinite(p) || !std::isfinite(t)) {
        throw UserError(where, fmt::format("colour of ray {} is not finite", j),
                        fmt::format("pred {} true {}", p, t), "finite colours");
      }
      const double d = static_cast<double>(p) - static_cast<double>(t);
      sum += d * d;
    }
    errors[j] = static_cast<float>(std::sqrt(sum));
  }
  return errors;
}

std::vector<float> ScoresFromErrors(std::span<const float> errors, std::span<const float> u,
                                    double epsilon, const std::string& where) {
  ValidateEpsilon(epsilon, where);
  RequireSize(u.size(), errors.size(), where, "uncertainty");
  RequireNonNegativeFinite(errors, where, "error");
  RequireNonNegativeFinite(u, where, "uncertainty");
  std::vector<float> scores(errors.size());
  for (size_t j = 0; j < errors.size(); ++j) {
    scores[j] = static_cast<float>(static_cast<double>(errors[j]) /
                                   std::sqrt(static_cast<double>(u[j]) + epsilon));
  }
  return scores;
}

std::vector<float> ComputeScores(std::span<const float> pred_rgb, std::span<const float> true_rgb,
                                 std::span<const float> u, double epsilon,
                                 const std::string& where) {
  const std::vector<float> errors = ColorErrors(pred_rgb, true_rgb, where);
  return ScoresFromErrors(errors, u, epsilon, where);
}

std::vector<float> PlantResiduals::Uncertainty(UncertaintySource source) const {
  switch (source) {
    case UncertaintySource::kAleatoric:
      return u_al;
    case UncertaintySource::kEpistemic:
      return u_ep;
    case UncertaintySource::kTotal:
      break;
  }
  THROW_CHECK_EQ(u_al.size(), u_ep.size());
  std::vector<float> total(u_al.size());
  for (size_t j = 0; j < total.size(); ++j) total[j] = u_al[j] + u_ep[j];
  return total;
}

PlantScores PlantResiduals::Scores(UncertaintySource source, double epsilon,
                                   const std::string& where) const {
  return {plant, ScoresFromErrors(error, Uncertainty(source), epsilon, where)};
}

void PlantResiduals::Validate(const std::string& where) const {
  RequireSize(u_al.size(), error.size(), where, "U_al");
  RequireSize(u_ep.size(), error.size(), where, "U_ep");
  RequireNonNegativeFinite(error, where, "error");
  RequireNonNegativeFinite(u_al, where, "U_al");
  RequireNonNegativeFinite(u_ep, where, "U_ep");
}

PlantResiduals MakePlantResiduals(std::string plant, std::span<const float> pred_rgb,
                                  std::span<const float> true_rgb, std::span<const float> u_al,
                                  std::span<const float> u_ep, const std::string& where) {
  PlantResiduals r;
  r.plant = std::move(plant);
  r.error = ColorErrors(pred_rgb, true_rgb, where);
  r.u_al.assign(u_al.begin(), u_al.end());
  r.u_ep.assign(u_ep.begin(), u_ep.end());
  r.Validate(where);
  return r;
}

std::vector<PlantScores> ScoresOfPlants(const std::vector<PlantResiduals>& plants,
                                        UncertaintySource source, double epsilon) {
  std::vector<PlantScores> out;
  out.reserve(plants.size());
  for (const PlantResiduals& p : plants) out.push_back(p.Scores(source, epsilon, p.plant));
  return out;
}

std::vector<float> PooledScores(const std::vector<PlantScores>& plants) {
  size_t n = 0;
  for (const PlantScores& p : plants) n += p.scores.size();
  std::vector<float> pooled;
  pooled.reserve(n);
  for (const PlantScores& p : plants) pooled.insert(pooled.end(), p.scores.begin(), p.scores.end());
  return pooled;
}

}  // namespace plantnerf::conformal
