#include "core/synth/plant.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/synth/plant_parts.h"
#include "core/util/check.h"
#include "core/util/rng.h"

namespace plantnerf::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kGoldenAngle = 137.50776405;  // degrees

double Deg(double d) { return d * kPi / 180.0; }

// Builds one species. Shared state: the mesh, edge distances, traits.
class Builder {
 public:
  Builder(const PlantOptions& options)
      : options_(options), rng_(DeriveSeed(options.seed, static_cast<uint64_t>(options.species))) {}

  SynthPlant Build() {
    switch (options_.species) {
      case Species::kRosette: BuildRosette(); break;
      case Species::kStrapLeaf: BuildStrapLeaf(); break;
      case Species::kCompoundLeaf: BuildCompoundLeaf(); break;
    }
    SynthPlant plant;
    plant.mesh = std::move(mesh_);
    plant.mesh.vertex_scalars[kEdgeDistanceScalar] = std::move(edge_);
    plant.texture = MakePlantAtlas(options_.texture_size, DeriveSeed(options_.seed, 99));
    traits_.species = SpeciesName(options_.species);
    traits_.seed = options_.seed;
    const auto box = plant.mesh.BoundingBox();
    traits_.bbox_min = box.min().cast<double>();
    traits_.bbox_max = box.max().cast<double>();
    traits_.height_m = traits_.bbox_max.z() - std::min(0.0, traits_.bbox_min.z());
    traits_.leaf_area_m2 = plant.mesh.AreaWithLabel(static_cast<int>(OrganLabel::kLeaf));
    plant.traits = traits_;
    THROW_CHECK(plant.mesh.IsConsistent());
    return plant;
  }

 private:
  double S(double metres) const { return metres * options_.size_scale; }
  double U(double lo, double hi) { return rng_.Uniform(lo, hi); }
  Eigen::Vector3f Jitter(const Eigen::Vector3f& c, double amount) {
    return (c * static_cast<float>(1.0 + U(-amount, amount)))
        .cwiseMin(Eigen::Vector3f::Ones());
  }

  void Leaf(const LeafShape& shape, const Eigen::Vector3d& base, const Eigen::Vector3f& color) {
    AppendLeaf(shape, base, color, options_.leaf_length_segments, options_.leaf_width_segments,
               &mesh_, &edge_);
  }
  void Tube(const std::vector<Eigen::Vector3d>& pts, const std::vector<double>& radii,
            const Eigen::Vector3f& color) {
    AppendTube(pts, radii, color, static_cast<int>(OrganLabel::kStem), options_.tube_sides, &mesh_,
               &edge_);
  }

  // A curved main stem from the origin: points, radii (tapering r0 → r1), sampled by arc fraction.
  void MainStem(double height, double lean, double r0, double r1, int samples,
                std::vector<Eigen::Vector3d>* points) {
    const double lean_dir = U(0, 2 * kPi);
    const Eigen::Vector3d p0(0, 0, 0);
    const Eigen::Vector3d p1(0.5 * lean * std::cos(lean_dir + 0.8), 0.5 * lean * std::sin(lean_dir + 0.8),
                             0.5 * height);
    const Eigen::Vector3d p2(lean * std::cos(lean_dir), lean * std::sin(lean_dir), height);
    points->clear();
    std::vector<double> radii;
    for (int i = 0; i <= samples; ++i) {
      const double t = static_cast<double>(i) / samples;
      points->push_back(Bezier(p0, p1, p2, t));
      radii.push_back(r0 + (r1 - r0) * t);
    }
    double length = 0;
    for (size_t i = 1; i < points->size(); ++i) length += ((*points)[i] - (*points)[i - 1]).norm();
    traits_.stem_length_m = length;
    Tube(*points, radii, stem_color_);
  }

  // Point at arc-length fraction f of a polyline.
  static Eigen::Vector3d AtFraction(const std::vector<Eigen::Vector3d>& pts, double f) {
    const double x = std::clamp(f, 0.0, 1.0) * (pts.size() - 1);
    const size_t i = std::min(static_cast<size_t>(x), pts.size() - 2);
    return pts[i] + (x - i) * (pts[i + 1] - pts[i]);
  }

  // Records nodes at the given heights along the main stem: internodes and divergence angles.
  void RecordNodes(const std::vector<Eigen::Vector3d>& node_points, const std::vector<double>& azimuths) {
    for (size_t i = 1; i < node_points.size(); ++i) {
      traits_.internode_lengths_m.push_back((node_points[i] - node_points[i - 1]).norm());
    }
    for (size_t i = 1; i < azimuths.size(); ++i) {
      double d = std::fmod((azimuths[i] - azimuths[i - 1]) * 180.0 / kPi, 360.0);
      if (d < 0) d += 360.0;
      traits_.divergence_angles_deg.push_back(d);
    }
  }

  void BuildRosette() {
    stem_color_ = Eigen::Vector3f(0.45f, 0.6f, 0.28f);
    const Eigen::Vector3f leaf_color(0.27f, 0.52f, 0.17f);
    const int n_leaves = 9 + static_cast<int>(rng_.UniformInt(6));
    const double max_len = S(U(0.035, 0.05));
    double azimuth = U(0, 2 * kPi);
    std::vector<double> azimuths;
    for (int i = 0; i < n_leaves; ++i) {
      const double age = 1.0 - static_cast<double>(i) / n_leaves;  // 1 = oldest (outer)
      LeafShape leaf;
      const double total = max_len * (0.55 + 0.45 * std::sin(kPi * (0.25 + 0.7 * age))) * U(0.9, 1.1);
      const double petiole = total * U(0.25, 0.35);
      leaf.length = total - petiole;
      leaf.max_width = leaf.length * U(0.5, 0.65);
      leaf.peak_at = U(0.5, 0.65);
      leaf.fullness = 0.7;
      leaf.teeth = 5 + static_cast<int>(rng_.UniformInt(3));
      leaf.tooth_depth = U(0.05, 0.12);
      leaf.elevation = Deg(12 + 40 * (1 - age) + U(-5, 5));
      leaf.droop = U(0.3, 0.6) * age;
      leaf.cup = U(0.1, 0.25);
      leaf.azimuth = azimuth;
      const Eigen::Vector3d dir(std::cos(azimuth), std::sin(azimuth), 0);
      const Eigen::Vector3d base(0, 0, S(0.002) + 0.0005 * i);
      const Eigen::Vector3d petiole_end = base + petiole * (std::cos(leaf.elevation) * dir +
                                                            Eigen::Vector3d(0, 0, std::sin(leaf.elevation)));
      Tube({base, petiole_end}, {S(0.0012), S(0.0008)}, stem_color_);
      Leaf(leaf, petiole_end, Jitter(leaf_color, 0.08));
      azimuths.push_back(azimuth);
      azimuth += Deg(kGoldenAngle + U(-8, 8));
      ++traits_.num_leaves;
    }
    // Flowering stem with cauline leaves, a side branch, flowers and siliques.
    const double height = S(U(0.12, 0.2));
    std::vector<Eigen::Vector3d> stem;
    MainStem(height, S(U(0.005, 0.02)), S(0.0012), S(0.0006), 24, &stem);
    const int n_nodes = 3 + static_cast<int>(rng_.UniformInt(2));
    std::vector<Eigen::Vector3d> nodes = {stem.front()};
    std::vector<double> node_azimuths;
    double f = 0.0;
    double node_az = U(0, 2 * kPi);
    for (int k = 0; k < n_nodes; ++k) {
      f += (k == 0 ? U(0.25, 0.35) : U(0.12, 0.18));
      const Eigen::Vector3d at = AtFraction(stem, f);
      nodes.push_back(at);
      LeafShape cauline;
      cauline.length = S(U(0.012, 0.02));
      cauline.max_width = cauline.length * 0.35;
      cauline.peak_at = 0.4;
      cauline.teeth = 3;
      cauline.tooth_depth = 0.05;
      cauline.elevation = Deg(U(35, 50));
      cauline.droop = 0.3;
      cauline.cup = 0.1;
      cauline.azimuth = node_az;
      Leaf(cauline, at, Jitter(leaf_color, 0.05));
      ++traits_.num_leaves;
      if (k == 1) {  // a side branch with its own flowers
        const Eigen::Vector3d dir(std::cos(node_az + 0.3), std::sin(node_az + 0.3), 0);
        const double blen = S(U(0.03, 0.05));
        const Eigen::Vector3d tip = at + blen * (0.6 * dir + Eigen::Vector3d(0, 0, 0.8));
        Tube({at, 0.5 * (at + tip) + Eigen::Vector3d(0, 0, 0.2 * blen), tip}, {S(0.0008), S(0.0007), S(0.0005)},
             stem_color_);
        if (options_.flowers) Inflorescence(tip, Eigen::Vector3d(0.3 * dir.x(), 0.3 * dir.y(), 1.0));
      }
      node_azimuths.push_back(node_az);
      node_az += Deg(kGoldenAngle + U(-10, 10));
    }
    nodes.push_back(stem.back());
    RecordNodes(nodes, node_azimuths);
    for (size_t i = 1; i < azimuths.size(); ++i) {
      traits_.rosette_divergence_angles_deg.push_back(
          std::fmod(std::fmod((azimuths[i] - azimuths[i - 1]) * 180.0 / kPi, 360.0) + 360.0, 360.0));
    }
    const Eigen::Vector3d top_axis = (stem.back() - stem[stem.size() - 2]).normalized();
    if (options_.flowers) Inflorescence(stem.back(), top_axis);
    if (options_.fruits) {
      // Siliques: thin pods on short pedicels below the top.
      for (int k = 0; k < 5; ++k) {
        const Eigen::Vector3d at = AtFraction(stem, 0.8 + 0.035 * k);
        const double az = U(0, 2 * kPi);
        const Eigen::Vector3d out(std::cos(az), std::sin(az), 0.0);
        const Eigen::Vector3d a = at + S(0.003) * (out + Eigen::Vector3d(0, 0, 0.5));
        const Eigen::Vector3d b = a + S(U(0.01, 0.014)) * (0.45 * out + Eigen::Vector3d(0, 0, 0.9)).normalized();
        Tube({at, a}, {S(0.0004), S(0.0004)}, stem_color_);
        AppendTube({a, 0.5 * (a + b), b}, {S(0.0007), S(0.0008), S(0.0004)},
                   Eigen::Vector3f(0.55f, 0.65f, 0.3f), static_cast<int>(OrganLabel::kFruit),
                   options_.tube_sides, &mesh_, &edge_);
        ++traits_.num_fruits;
      }
    }
  }

  void Inflorescence(const Eigen::Vector3d& at, const Eigen::Vector3d& axis) {
    const int n = 3 + static_cast<int>(rng_.UniformInt(3));
    for (int i = 0; i < n; ++i) {
      const double az = 2 * kPi * i / n + U(-0.3, 0.3);
      const Eigen::Vector3d out(std::cos(az), std::sin(az), 0.0);
      const Eigen::Vector3d c = at + S(0.004) * out + axis.normalized() * S(U(0.0, 0.004));
      Tube({at, c}, {S(0.0004), S(0.0003)}, stem_color_);
      AppendFlower(c, (axis.normalized() + 0.8 * out).normalized(), S(0.0035), 4,
                   Eigen::Vector3f(0.95f, 0.95f, 0.9f), &mesh_, &edge_);
      ++traits_.num_fruits;
    }
  }

  void BuildStrapLeaf() {
    stem_color_ = Eigen::Vector3f(0.55f, 0.65f, 0.32f);
    const Eigen::Vector3f leaf_color(0.3f, 0.56f, 0.2f);
    const double height = S(U(0.55, 0.8));
    std::vector<Eigen::Vector3d> stem;
    MainStem(height, S(U(0.0, 0.03)), S(0.011), S(0.005), 32, &stem);
    const int n_nodes = 7 + static_cast<int>(rng_.UniformInt(3));
    std::vector<double> weights;
    double total = 0;
    for (int k = 0; k < n_nodes; ++k) {
      weights.push_back(0.6 + 0.8 * std::sin(kPi * (k + 0.5) / n_nodes) * U(0.85, 1.15));
      total += weights.back();
    }
    std::vector<Eigen::Vector3d> nodes = {stem.front()};
    std::vector<double> azimuths;
    double f = 0.0;
    double azimuth = U(0, 2 * kPi);
    for (int k = 0; k < n_nodes; ++k) {
      f += 0.88 * weights[k] / total;
      const Eigen::Vector3d at = AtFraction(stem, f);
      nodes.push_back(at);
      LeafShape leaf;
      leaf.length = S(U(0.3, 0.45)) * (0.6 + 0.5 * std::sin(kPi * (k + 1.0) / (n_nodes + 1)));
      leaf.max_width = S(U(0.05, 0.07));
      leaf.peak_at = U(0.3, 0.45);
      leaf.fullness = 0.35;
      leaf.teeth = 0;
      leaf.tooth_depth = 0.0;
      leaf.elevation = Deg(U(55, 75));
      leaf.droop = U(1.6, 2.3) * (0.7 + 0.3 * static_cast<double>(n_nodes - k) / n_nodes);
      leaf.cup = -U(0.1, 0.2);
      leaf.wave = U(0.05, 0.12);
      leaf.azimuth = azimuth;
      const Eigen::Vector3d out(std::cos(azimuth), std::sin(azimuth), 0.0);
      Leaf(leaf, at + out * S(0.008), Jitter(leaf_color, 0.08));
      azimuths.push_back(azimuth);
      azimuth += Deg(180.0 + U(-12, 12));
      ++traits_.num_leaves;
    }
    nodes.push_back(stem.back());
    RecordNodes(nodes, azimuths);
    if (options_.flowers) {  // tassel: a few thin spikes at the top
      const int spikes = 4 + static_cast<int>(rng_.UniformInt(3));
      for (int i = 0; i < spikes; ++i) {
        const double az = 2 * kPi * i / spikes + U(-0.2, 0.2);
        const Eigen::Vector3d out(std::cos(az), std::sin(az), 0.0);
        const Eigen::Vector3d a = stem.back();
        const double len = S(U(0.08, 0.14));
        const Eigen::Vector3d b = a + len * (0.5 * out + Eigen::Vector3d(0, 0, 0.7));
        const Eigen::Vector3d c = a + len * (1.0 * out + Eigen::Vector3d(0, 0, 0.6));
        std::vector<Eigen::Vector3d> pts;
        for (int t = 0; t <= 6; ++t) pts.push_back(Bezier(a, b, c, t / 6.0));
        AppendTube(pts, std::vector<double>(pts.size(), S(0.0018)),
                   Eigen::Vector3f(0.8f, 0.7f, 0.4f), static_cast<int>(OrganLabel::kFruit),
                   options_.tube_sides, &mesh_, &edge_);
        ++traits_.num_fruits;
      }
    }
  }

  void BuildCompoundLeaf() {
    stem_color_ = Eigen::Vector3f(0.38f, 0.55f, 0.22f);
    const Eigen::Vector3f leaf_color(0.22f, 0.46f, 0.16f);
    const double height = S(U(0.3, 0.45));
    std::vector<Eigen::Vector3d> stem;
    MainStem(height, S(U(0.01, 0.04)), S(0.006), S(0.003), 32, &stem);
    const int n_nodes = 5 + static_cast<int>(rng_.UniformInt(3));
    std::vector<Eigen::Vector3d> nodes = {stem.front()};
    std::vector<double> azimuths;
    double azimuth = U(0, 2 * kPi);
    for (int k = 0; k < n_nodes; ++k) {
      const double f = 0.15 + 0.8 * (k + U(-0.2, 0.2)) / n_nodes;
      const Eigen::Vector3d at = AtFraction(stem, f);
      nodes.push_back(at);
      const double rachis_len = S(U(0.12, 0.18)) * (1.0 - 0.4 * k / n_nodes);
      CompoundLeaf(at, azimuth, rachis_len, Jitter(leaf_color, 0.08));
      azimuths.push_back(azimuth);
      if (options_.fruits && k >= 1 && k <= 2) FruitTruss(AtFraction(stem, f + 0.4 / n_nodes), azimuth + kPi);
      azimuth += Deg(kGoldenAngle + U(-10, 10));
      ++traits_.num_leaves;
    }
    nodes.push_back(stem.back());
    RecordNodes(nodes, azimuths);
  }

  void CompoundLeaf(const Eigen::Vector3d& at, double azimuth, double length,
                    const Eigen::Vector3f& color) {
    const Eigen::Vector3d out(std::cos(azimuth), std::sin(azimuth), 0.0);
    const double elevation = Deg(U(30, 50));
    const Eigen::Vector3d p0 = at;
    const Eigen::Vector3d p1 = at + 0.55 * length * (std::cos(elevation) * out +
                                                     Eigen::Vector3d(0, 0, std::sin(elevation)));
    const Eigen::Vector3d p2 = at + length * out + Eigen::Vector3d(0, 0, 0.05 * length);
    std::vector<Eigen::Vector3d> rachis;
    std::vector<double> radii;
    for (int t = 0; t <= 10; ++t) {
      rachis.push_back(Bezier(p0, p1, p2, t / 10.0));
      radii.push_back(S(0.0022) * (1.0 - 0.6 * t / 10.0));
    }
    Tube(rachis, radii, stem_color_);
    const int pairs = 3 + static_cast<int>(rng_.UniformInt(2));
    auto leaflet = [&](double t, double side_angle, double scale) {
      const Eigen::Vector3d base = Bezier(p0, p1, p2, t);
      LeafShape leaf;
      leaf.length = S(U(0.045, 0.065)) * scale;
      leaf.max_width = leaf.length * U(0.45, 0.6);
      leaf.peak_at = U(0.35, 0.45);
      leaf.fullness = 0.9;
      leaf.teeth = 6 + static_cast<int>(rng_.UniformInt(3));
      leaf.tooth_depth = U(0.1, 0.18);
      leaf.elevation = Deg(U(-5, 15));
      leaf.droop = U(0.2, 0.5);
      leaf.cup = U(0.1, 0.25);
      leaf.azimuth = azimuth + side_angle;
      Leaf(leaf, base, Jitter(color, 0.05));
    };
    for (int p = 0; p < pairs; ++p) {
      const double t = 0.25 + 0.65 * p / pairs;
      leaflet(t, Deg(U(60, 80)), 0.8 + 0.2 * p / pairs);
      leaflet(t + 0.03, -Deg(U(60, 80)), 0.8 + 0.2 * p / pairs);
    }
    leaflet(1.0, Deg(U(-10, 10)), 1.1);
  }

  void FruitTruss(const Eigen::Vector3d& at, double azimuth) {
    const Eigen::Vector3d out(std::cos(azimuth), std::sin(azimuth), 0.0);
    const Eigen::Vector3d hub = at + S(0.025) * out - Eigen::Vector3d(0, 0, S(0.01));
    Tube({at, 0.5 * (at + hub) + Eigen::Vector3d(0, 0, S(0.004)), hub}, {S(0.0015), S(0.0013), S(0.0012)},
         stem_color_);
    const int n = 2 + static_cast<int>(rng_.UniformInt(3));
    for (int i = 0; i < n; ++i) {
      const double az = azimuth + 2 * kPi * i / n;
      const Eigen::Vector3d dir(std::cos(az), std::sin(az), -1.2);
      const double radius = S(U(0.01, 0.015));
      const Eigen::Vector3d c = hub + (S(0.008) + radius) * dir.normalized();
      Tube({hub, c - radius * dir.normalized()}, {S(0.001), S(0.0009)}, stem_color_);
      const double ripeness = U(0, 1);
      const Eigen::Vector3f color(0.55f + 0.35f * static_cast<float>(ripeness),
                                  0.5f - 0.38f * static_cast<float>(ripeness), 0.08f);
      AppendSphere(c, radius, color, static_cast<int>(OrganLabel::kFruit), 8, 12, &mesh_, &edge_);
      ++traits_.num_fruits;
    }
  }

  const PlantOptions& options_;
  Rng rng_;
  TriangleMesh mesh_;
  std::vector<float> edge_;
  PlantTraits traits_;
  Eigen::Vector3f stem_color_ = Eigen::Vector3f(0.4f, 0.55f, 0.25f);
};

}  // namespace

std::string SpeciesName(Species species) {
  switch (species) {
    case Species::kRosette: return "rosette";
    case Species::kStrapLeaf: return "strap-leaf";
    case Species::kCompoundLeaf: return "compound-leaf";
  }
  return "unknown";
}

std::optional<Species> SpeciesFromName(const std::string& name) {
  if (name == "rosette" || name == "arabidopsis") return Species::kRosette;
  if (name == "strap-leaf" || name == "maize") return Species::kStrapLeaf;
  if (name == "compound-leaf" || name == "tomato") return Species::kCompoundLeaf;
  return std::nullopt;
}

std::vector<Species> AllSpecies() {
  return {Species::kRosette, Species::kStrapLeaf, Species::kCompoundLeaf};
}

bool PlantOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!(size_scale > 0.0) || !std::isfinite(size_scale)) return fail(fmt::format("size_scale must be > 0 (got {})", size_scale));
  if (leaf_length_segments < 4) return fail(fmt::format("leaf_length_segments must be >= 4 (got {})", leaf_length_segments));
  if (leaf_width_segments < 2 || leaf_width_segments % 2) return fail(fmt::format("leaf_width_segments must be even and >= 2 (got {})", leaf_width_segments));
  if (tube_sides < 3) return fail(fmt::format("tube_sides must be >= 3 (got {})", tube_sides));
  if (texture_size < 16 || texture_size > 8192) return fail(fmt::format("texture_size must be in [16, 8192] (got {})", texture_size));
  return true;
}

Json PlantTraits::ToJson() const {
  Json j;
  j["species"] = species;
  j["seed"] = seed;
  j["units"] = "metres, degrees; world z up, plant base at the origin";
  j["height_m"] = height_m;
  j["leaf_area_m2"] = leaf_area_m2;
  j["stem_length_m"] = stem_length_m;
  j["internode_lengths_m"] = internode_lengths_m;
  j["divergence_angles_deg"] = divergence_angles_deg;
  if (!rosette_divergence_angles_deg.empty()) j["rosette_divergence_angles_deg"] = rosette_divergence_angles_deg;
  j["num_leaves"] = num_leaves;
  j["num_fruits_or_flowers"] = num_fruits;
  j["bbox_min"] = {bbox_min.x(), bbox_min.y(), bbox_min.z()};
  j["bbox_max"] = {bbox_max.x(), bbox_max.y(), bbox_max.z()};
  return j;
}

SynthPlant GeneratePlant(const PlantOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("plant options", error);
  return Builder(options).Build();
}

}  // namespace plantnerf::synth
