#include "core/field/cuda/field_params.h"

#include <fmt/format.h>

#include "core/util/check.h"

namespace plantnerf::cuda {
namespace {

MlpParams MakeMlpParams(const MlpShape& shape) {
  MlpParams p;
  p.input_dim = shape.input_dim;
  p.hidden_dim = shape.hidden_dim;
  p.num_hidden = shape.num_hidden_layers;
  p.output_dim = shape.output_dim;
  int offset = 0;
  for (int l = 0; l <= p.num_hidden; ++l) {
    const int in = l == 0 ? p.input_dim : p.hidden_dim;
    const int out = l == p.num_hidden ? p.output_dim : p.hidden_dim;
    p.w_offset[l] = offset;
    offset += in * out;
    p.b_offset[l] = offset;
    offset += out;
  }
  p.num_floats = offset;
  return p;
}

DropoutParams MakeDropoutParams(const DropoutMasks& masks, const uint64_t* pool) {
  DropoutParams d;
  d.scale = masks.scale;
  d.seed = masks.mode.seed;
  d.pool = pool;
  switch (masks.mode.kind) {
    case DropoutMode::Kind::kOff: d.kind = 0; break;
    case DropoutMode::Kind::kPerSample: d.kind = 1; break;
    case DropoutMode::Kind::kFixedPass: d.kind = 2; break;
  }
  THROW_CHECK(masks.words <= 1 || d.kind == 0);
  for (size_t l = 0; l < masks.fixed.size() && l < static_cast<size_t>(kMaxHidden); ++l)
    d.fixed[l] = masks.fixed[l];
  return d;
}

}  // namespace

bool FitsKernels(const DualHeadField& field, std::string* why) {
  auto fail = [&](const std::string& reason) {
    if (why) *why = reason;
    return false;
  };
  const DualHeadConfig& c = field.config();
  if (!c.use_hash_grid) return fail("the CUDA kernels need a hash-grid encoding");
  if (!c.direction_sh) return fail("the CUDA kernels need spherical-harmonics directions");
  if (!c.trunk.skip_layers.empty()) return fail("the CUDA kernels have no skip layers");
  for (const MlpShape* s : {&c.trunk, &c.color}) {
    if (s->input_dim > kMaxWidth || s->hidden_dim > kMaxWidth || s->output_dim > kMaxWidth)
      return fail(fmt::format("the CUDA kernels take layers up to {} wide", kMaxWidth));
    if (s->num_hidden_layers > kMaxHidden)
      return fail(fmt::format("the CUDA kernels take up to {} hidden layers", kMaxHidden));
  }
  if (c.hash_grid.num_levels > kMaxLevels || c.hash_grid.features_per_level > 8)
    return fail("hash grid too large for the CUDA kernels");
  return true;
}

FieldParams MakeFieldParams(DualHeadField& field) {
  std::string why;
  THROW_CHECK_MSG(FitsKernels(field, &why), "{}", why);
  const DualHeadConfig& c = field.config();
  FieldParams p;
  HashGridEncoding* grid = field.hash_grid();
  const HashGridOptions& go = grid->options();
  p.grid.num_levels = go.num_levels;
  p.grid.features = go.features_per_level;
  for (int l = 0; l < go.num_levels; ++l) {
    const int res = grid->LevelResolution(l);
    p.grid.resolution[l] = res;
    p.grid.offset[l] = grid->LevelOffset(l);
    p.grid.dense[l] = grid->LevelIsDense(l) ? 1 : 0;
    p.grid.size[l] = grid->LevelIsDense(l)
                         ? static_cast<uint32_t>(uint64_t(res + 1) * (res + 1) * (res + 1))
                         : (uint32_t{1} << go.log2_table_size);
    p.grid.weight[l] = 1.0f;
  }
  p.grid.total_rows = static_cast<uint32_t>(grid->table()->values.size() / go.features_per_level);
  p.trunk = MakeMlpParams(c.trunk);
  p.color = MakeMlpParams(c.color);
  THROW_CHECK_EQ(static_cast<size_t>(p.trunk.num_floats), field.trunk().params()->values.size());
  THROW_CHECK_EQ(static_cast<size_t>(p.color.num_floats),
                 field.color_mlp().params()->values.size());
  p.geo_begin = c.feed_heads_to_color ? 0 : 2;
  p.geo_dim = c.trunk.output_dim - p.geo_begin;
  THROW_CHECK_EQ(p.geo_dim + 16, c.color.input_dim);
  p.trunc_exp = c.density_activation == DensityActivation::kTruncExp ? 1 : 0;
  p.beta_min = c.beta_min;
  p.beta_max = c.beta_max;
  return p;
}

void SetPassParams(DualHeadField& field, const DropoutMode& dropout, const uint64_t* trunk_pool,
                   const uint64_t* color_pool, FieldParams* params) {
  HashGridEncoding* grid = field.hash_grid();
  for (int l = 0; l < params->grid.num_levels; ++l) params->grid.weight[l] = grid->LevelWeight(l);
  params->trunk_dropout = MakeDropoutParams(field.trunk().Prepare(dropout), trunk_pool);
  params->color_dropout = MakeDropoutParams(field.color_mlp().Prepare(dropout), color_pool);
}

}  // namespace plantnerf::cuda
