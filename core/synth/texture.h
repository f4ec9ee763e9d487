// A small RGB8 texture type for synth plants and the procedural texture atlas they index.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace plantnerf::synth {

// Row-major RGB8 texture, row 0 at v = 0.
struct RgbTexture {
  int width = 0;              // pixels
  int height = 0;             // pixels
  std::vector<uint8_t> rgb;   // width * height * 3 bytes

  // Texel (nearest) at uv in [0, 1]², as floats in [0, 1].
  Eigen::Vector3f Sample(const Eigen::Vector2f& uv) const;
};

// Atlas layout: leaves use u in [0, 0.5) with leaf coordinates (across a ∈ [−1, 1], along
// s ∈ [0, 1]) mapped by LeafUv; stems, fruits and flowers use u in [0.5, 1] (fine mottling).
// Values multiply the vertex colour; the base level is about 0.8 so veins can be brighter.
RgbTexture MakePlantAtlas(int size, uint64_t seed);

// Atlas uv of leaf coordinates (a across in [−1, 1], s along in [0, 1]).
inline Eigen::Vector2f LeafUv(double a, double s) {
  return {static_cast<float>(0.25 + 0.24 * a), static_cast<float>(0.01 + 0.98 * s)};
}
// Atlas uv for stems/fruits from two periodic coordinates in [0, 1).
inline Eigen::Vector2f BarkUv(double around, double along) {
  return {static_cast<float>(0.51 + 0.48 * around), static_cast<float>(0.01 + 0.98 * along)};
}

}  // namespace plantnerf::synth
