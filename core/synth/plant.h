// Seeded procedural plants with exact ground truth: a triangle mesh with per-face organ labels,
// a texture atlas (veins, mottling), and the traits a phenotyper measures (height, internode
// lengths, divergence angles, leaf area), all in metres, world frame z up, the plant's base at
// the origin. Same options and seed → byte-identical output.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry/triangle_mesh.h"
#include "core/synth/texture.h"
#include "core/util/json.h"

namespace plantnerf::synth {

// Species-like presets.
enum class Species {
  kRosette,       // Arabidopsis-like: rosette of serrated leaves, thin flowering stem, flowers, siliques
  kStrapLeaf,     // maize-like: tall stem, distichous long strap leaves that arch over, tassel
  kCompoundLeaf,  // tomato-like: spiral compound leaves with serrated leaflets, optional fruits
};

// "rosette", "strap-leaf", "compound-leaf".
std::string SpeciesName(Species species);
// Inverse of SpeciesName (also accepts "arabidopsis", "maize", "tomato"); nullopt otherwise.
std::optional<Species> SpeciesFromName(const std::string& name);
// All species, in enum order.
std::vector<Species> AllSpecies();

// Options of GeneratePlant.
struct PlantOptions {
  Species species = Species::kRosette;  // which preset
  uint64_t seed = 1;                    // random seed: every shape parameter derives from it
  double size_scale = 1.0;              // multiplies every length (1 = natural size), > 0
  bool fruits = true;                   // add fruits (compound-leaf) / siliques (rosette)
  bool flowers = true;                  // add flowers (rosette) / a tassel (strap-leaf)
  int leaf_length_segments = 28;        // mesh rows along a leaf blade (≥ 4); more = finer serration
  int leaf_width_segments = 8;          // mesh columns across a leaf blade (≥ 2, even)
  int tube_sides = 8;                   // sides of stem tubes (≥ 3)
  int texture_size = 512;               // texture atlas side in pixels (≥ 16)

  // True when every field is in range; otherwise writes the reason to *error.
  bool IsValid(std::string* error) const;
};

// Ground-truth traits (metres, degrees).
struct PlantTraits {
  std::string species;                       // SpeciesName
  uint64_t seed = 0;                         // the seed used
  double height_m = 0;                       // top of the mesh above the ground (z max − z min)
  double leaf_area_m2 = 0;                   // one-sided area of the leaf faces
  double stem_length_m = 0;                  // length of the main stem
  std::vector<double> internode_lengths_m;   // along the main stem, base → top, between nodes
  std::vector<double> divergence_angles_deg; // azimuth between successive organs at the main-stem
                                             // nodes (the ROMI phyllotaxis), in [0, 360)
  std::vector<double> rosette_divergence_angles_deg;  // rosette only: between successive rosette leaves
  int num_leaves = 0;                        // leaves (blades; a compound leaf counts its leaflets once as one leaf)
  int num_fruits = 0;                        // fruits and flowers
  Eigen::Vector3d bbox_min = Eigen::Vector3d::Zero();  // mesh bounding box
  Eigen::Vector3d bbox_max = Eigen::Vector3d::Zero();

  // As JSON (traits.json).
  Json ToJson() const;
};

// A generated plant.
struct SynthPlant {
  TriangleMesh mesh;     // labelled GT mesh (face_labels = OrganLabel), colours, normals, uvs,
                         // vertex scalar "edge_distance_m" (distance to the leaf boundary; 1 off leaves)
  RgbTexture texture;    // atlas the mesh's uvs index (multiplies the vertex colour)
  PlantTraits traits;    // measured from the construction, not estimated
};

// Name of the per-vertex scalar holding the distance to the nearest leaf boundary, in metres.
inline constexpr const char* kEdgeDistanceScalar = "edge_distance_m";

// Generates a plant. Throws UserError when options are invalid.
SynthPlant GeneratePlant(const PlantOptions& options);

}  // namespace plantnerf::synth
