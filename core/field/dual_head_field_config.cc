// DualHeadConfig: defaults per otype, JSON parsing and the resolved JSON; MakeField.
#include <cmath>

#include "core/field/dual_head_field.h"
#include "core/field/field_backend.h"
#include "core/util/check.h"

namespace plantnerf {

namespace {

constexpr const char* kContext = "field config";

std::string Ctx(const std::string& key) { return std::string(kContext) + ": " + key; }

void RequireRange(bool ok, const std::string& key, double value, const std::string& expected) {
  if (!ok) throw UserError(Ctx(key), "value out of range", fmt::format("{}", value), expected);
}

}  // namespace

DualHeadConfig DualHeadConfig::Defaults(const std::string& otype) {
  DualHeadConfig c;
  c.otype = otype;
  if (otype == "HashGridField") {
    c.use_hash_grid = true;
    c.direction_sh = true;
    c.trunk.hidden_dim = 64;
    c.trunk.num_hidden_layers = 1;
    c.geo_features = 14;
    c.color.hidden_dim = 64;
    c.color.num_hidden_layers = 2;
    c.feed_heads_to_color = true;
    c.annealing_min_levels = 4;
  } else if (otype == "NerfMlpField") {
    c.use_hash_grid = false;
    c.position_frequencies = 10;
    c.direction_sh = false;
    c.direction_frequencies = 4;
    c.trunk.hidden_dim = 256;
    c.trunk.num_hidden_layers = 8;
    c.trunk.skip_layers = {5};
    c.geo_features = 256;
    c.color.hidden_dim = 128;
    c.color.num_hidden_layers = 1;
    c.feed_heads_to_color = false;
    c.annealing_min_levels = 3;
  } else {
    throw UserError(Ctx("otype"), "unknown field type", otype, "HashGridField or NerfMlpField");
  }
  return c;
}

DualHeadConfig DualHeadConfig::FromJson(const Json& j) {
  if (!j.is_object()) throw UserError(kContext, "not a JSON object", DescribeJson(j), "an object");
  const std::string otype = JsonGetOr<std::string>(j, "otype", "HashGridField", kContext,
                                                   "\"HashGridField\" or \"NerfMlpField\"");
  DualHeadConfig c = Defaults(otype);
  if (j.contains("encoding")) {
    const Json& e = j.at("encoding");
    if (c.use_hash_grid) {
      c.hash_grid = HashGridOptions::FromJson(e, Ctx("encoding"));
    } else {
      c.position_frequencies =
          JsonGetOr<int>(e, "n_frequencies", c.position_frequencies, Ctx("encoding"), "an integer");
      RequireRange(c.position_frequencies >= 0 && c.position_frequencies <= 16,
                   "encoding.n_frequencies", c.position_frequencies, "0..16");
    }
  }
  if (j.contains("direction_encoding")) {
    const Json& d = j.at("direction_encoding");
    const std::string type = JsonGetOr<std::string>(d, "otype", "SphericalHarmonics",
                                                    Ctx("direction_encoding"),
                                                    "\"SphericalHarmonics\" or \"Frequency\"");
    if (type == "SphericalHarmonics") {
      c.direction_sh = true;
    } else if (type == "Frequency") {
      c.direction_sh = false;
      c.direction_frequencies = JsonGetOr<int>(d, "n_frequencies", c.direction_frequencies,
                                               Ctx("direction_encoding"), "an integer");
      RequireRange(c.direction_frequencies >= 0 && c.direction_frequencies <= 16,
                   "direction_encoding.n_frequencies", c.direction_frequencies, "0..16");
    } else {
      throw UserError(Ctx("direction_encoding.otype"), "unknown direction encoding", type,
                      "SphericalHarmonics or Frequency");
    }
  }
  auto read_mlp = [&](const char* key, MlpShape* shape, bool trunk) {
    if (!j.contains(key)) return;
    const Json& m = j.at(key);
    shape->hidden_dim = JsonGetOr<int>(m, "n_neurons", shape->hidden_dim, Ctx(key), "an integer");
    shape->num_hidden_layers =
        JsonGetOr<int>(m, "n_hidden_layers", shape->num_hidden_layers, Ctx(key), "an integer");
    RequireRange(shape->hidden_dim >= 1 && shape->hidden_dim <= 1024,
                 std::string(key) + ".n_neurons", shape->hidden_dim, "1..1024");
    RequireRange(shape->num_hidden_layers >= 1 && shape->num_hidden_layers <= 16,
                 std::string(key) + ".n_hidden_layers", shape->num_hidden_layers, "1..16");
    if (trunk) {
      shape->skip_layers =
          JsonGetOr<std::vector<int>>(m, "skip_layers", shape->skip_layers, Ctx(key),
                                      "an array of hidden layer indices");
      for (int s : shape->skip_layers)
        RequireRange(s >= 1 && s < shape->num_hidden_layers, "trunk.skip_layers", s,
                     "1 ≤ layer < n_hidden_layers");
      c.geo_features =
          JsonGetOr<int>(m, "n_geo_features", c.geo_features, Ctx(key), "an integer");
      RequireRange(c.geo_features >= 0 && c.geo_features <= 1024, "trunk.n_geo_features",
                   c.geo_features, "0..1024");
    }
  };
  read_mlp("trunk", &c.trunk, true);
  read_mlp("color_mlp", &c.color, false);
  c.feed_heads_to_color =
      JsonGetOr<bool>(j, "feed_heads_to_color", c.feed_heads_to_color, kContext, "true or false");
  c.dropout = JsonGetOr<float>(j, "dropout", c.dropout, kContext, "a number");
  RequireRange(c.dropout >= 0.0f && c.dropout <= 0.9f, "dropout", c.dropout, "0 ≤ p ≤ 0.9");
  c.beta_min = JsonGetOr<float>(j, "beta_min", c.beta_min, kContext, "a number");
  c.beta_max = JsonGetOr<float>(j, "beta_max", c.beta_max, kContext, "a number");
  RequireRange(c.beta_min > 0.0f && c.beta_min < 0.25f, "beta_min", c.beta_min, "0 < β_min < 0.25");
  RequireRange(c.beta_max > c.beta_min && c.beta_max <= 0.25f, "beta_max", c.beta_max,
               "β_min < β_max ≤ 0.25");
  const std::string act =
      JsonGetOr<std::string>(j, "density_activation",
                             c.density_activation == DensityActivation::kTruncExp ? "trunc_exp"
                                                                                   : "softplus",
                             kContext, "\"trunc_exp\" or \"softplus\"");
  if (act == "trunc_exp") {
    c.density_activation = DensityActivation::kTruncExp;
  } else if (act == "softplus") {
    c.density_activation = DensityActivation::kSoftplus;
  } else {
    throw UserError(Ctx("density_activation"), "unknown activation", act, "trunc_exp or softplus");
  }
  c.annealing_min_levels =
      JsonGetOr<int>(j, "annealing_min_levels", c.annealing_min_levels, kContext, "an integer");
  RequireRange(c.annealing_min_levels >= 0, "annealing_min_levels", c.annealing_min_levels, "≥ 0");
  if (c.feed_heads_to_color == false && c.geo_features == 0)
    throw UserError(Ctx("trunk.n_geo_features"), "the colour MLP would get no geometry input", "0",
                    "n_geo_features > 0 or feed_heads_to_color");
  return c;
}

Json DualHeadConfig::ToJson() const {
  Json j;
  j["otype"] = otype;
  if (use_hash_grid) {
    j["encoding"] = hash_grid.ToJson();
    j["encoding"]["otype"] = "HashGrid";
  } else {
    j["encoding"] = {{"otype", "Frequency"}, {"n_frequencies", position_frequencies}};
  }
  if (direction_sh) {
    j["direction_encoding"] = {{"otype", "SphericalHarmonics"}, {"degree", 4}};
  } else {
    j["direction_encoding"] = {{"otype", "Frequency"}, {"n_frequencies", direction_frequencies}};
  }
  j["trunk"] = {{"n_neurons", trunk.hidden_dim},
                {"n_hidden_layers", trunk.num_hidden_layers},
                {"skip_layers", trunk.skip_layers},
                {"n_geo_features", geo_features}};
  j["color_mlp"] = {{"n_neurons", color.hidden_dim}, {"n_hidden_layers", color.num_hidden_layers}};
  j["feed_heads_to_color"] = feed_heads_to_color;
  j["dropout"] = dropout;
  j["beta_min"] = beta_min;
  j["beta_max"] = beta_max;
  j["density_activation"] =
      density_activation == DensityActivation::kTruncExp ? "trunc_exp" : "softplus";
  j["annealing_min_levels"] = annealing_min_levels;
  return j;
}

std::unique_ptr<Field> MakeField(const Json& config, uint64_t seed) {
  return PlaceField(std::make_unique<DualHeadField>(DualHeadConfig::FromJson(config), seed),
                    CurrentFieldDevice());
}

int64_t Field::NumParameters() {
  int64_t total = 0;
  for (ParameterBlock* b : Parameters()) total += static_cast<int64_t>(b->values.size());
  return total;
}

void CopyParameters(Field& src, Field& dst) {
  auto a = src.Parameters();
  auto b = dst.Parameters();
  THROW_CHECK_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    THROW_CHECK_EQ(a[i]->values.size(), b[i]->values.size());
    b[i]->values = a[i]->values;
  }
}

}  // namespace plantnerf
