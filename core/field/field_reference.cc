#include "core/field/field_reference.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/util/check.h"
#include "core/util/file.h"
#include "core/util/rng.h"

namespace plantnerf {
namespace {

constexpr const char* kMagic = "PLANTNERF-FIELD-REFERENCE 1";

// Arrays that are inputs of the batch (not compared).
bool IsInput(const std::string& name) {
  return name == "positions" || name == "directions" || name == "d_sigma" || name == "d_rgb" ||
         name == "d_beta";
}

void StoreOutput(const std::string& prefix, const FieldOutput& out, FieldReference* ref) {
  ref->arrays[prefix + ".sigma"] = out.sigma;
  ref->arrays[prefix + ".rgb"] = out.rgb;
  ref->arrays[prefix + ".beta"] = out.beta;
}

}  // namespace

int64_t FieldReference::NumSamples() const {
  const auto it = arrays.find("positions");
  return it == arrays.end() ? 0 : static_cast<int64_t>(it->second.size() / 3);
}

FieldReference MakeFieldReferenceInputs(const Json& field_config, uint64_t seed, int64_t n) {
  THROW_CHECK_GT(n, 0);
  FieldReference ref;
  ref.config = field_config;
  ref.seed = seed;
  Rng rng(seed, 41);
  std::vector<float>& pos = ref.arrays["positions"];
  std::vector<float>& dir = ref.arrays["directions"];
  pos.resize(3 * n);
  dir.resize(3 * n);
  constexpr int kPerRay = 32;
  for (int64_t s0 = 0; s0 < n; s0 += kPerRay) {
    // A ray from a random origin in [-0.05, 1.05]^3 along a random direction.
    float o[3], d[3];
    double norm2 = 0;
    for (int a = 0; a < 3; ++a) {
      o[a] = static_cast<float>(rng.Uniform(-0.05, 1.05));
      d[a] = static_cast<float>(rng.Uniform(-1.0, 1.0));
      norm2 += double(d[a]) * d[a];
    }
    const float inv = static_cast<float>(1.0 / std::sqrt(std::max(norm2, 1e-12)));
    for (int a = 0; a < 3; ++a) d[a] *= inv;
    for (int64_t s = s0; s < std::min(n, s0 + kPerRay); ++s) {
      const float t = 0.02f * static_cast<float>(s - s0) + 0.01f * rng.Uniform();
      for (int a = 0; a < 3; ++a) {
        pos[3 * s + a] = o[a] + t * d[a];
        dir[3 * s + a] = d[a];
      }
    }
  }
  auto gradient = [&](const char* name, int64_t count) {
    std::vector<float>& g = ref.arrays[name];
    g.resize(count);
    for (float& v : g) v = static_cast<float>(rng.Uniform(-1.0, 1.0) / n);
  };
  gradient("d_sigma", n);
  gradient("d_rgb", 3 * n);
  gradient("d_beta", n);
  return ref;
}

void RunFieldReference(Field& field, FieldReference* ref) {
  // A fresh table is nearly zero (init_scale 1e-4), so every sample would give about the same σ
  // and colour and a wrong encoding could hide under the tolerance: draw the table from the seed.
  {
    Rng rng(ref->seed, 43);
    for (ParameterBlock* block : field.Parameters())
      if (block->sparse)
        for (float& v : block->values) v = static_cast<float>(rng.Uniform(-0.5, 0.5));
  }
  const int64_t n = ref->NumSamples();
  const float* pos = ref->arrays.at("positions").data();
  const float* dir = ref->arrays.at("directions").data();
  field.SetFrequencyAnnealing(ref->annealing);
  auto ws = field.MakeWorkspace();
  FieldOutput out;
  field.Forward(pos, dir, n, DropoutMode::Off(), &out, ws.get());
  StoreOutput("off", out, ref);

  field.ZeroGrad();
  field.Forward(pos, dir, n, DropoutMode::PerSample(ref->train_seed), &out, ws.get());
  StoreOutput("train", out, ref);
  field.Backward(ref->arrays.at("d_sigma").data(), ref->arrays.at("d_rgb").data(),
                 ref->arrays.at("d_beta").data(), ws.get());
  for (ParameterBlock* block : field.Parameters()) {
    if (!block->sparse) {
      ref->arrays["train.grad." + block->name] = block->grads;
      continue;
    }
    std::vector<uint32_t> rows = block->touched_rows;
    std::sort(rows.begin(), rows.end());
    std::vector<float> compact(rows.size() * block->row_size);
    for (size_t i = 0; i < rows.size(); ++i)
      std::copy_n(block->grads.data() + size_t{rows[i]} * block->row_size, block->row_size,
                  compact.data() + i * block->row_size);
    ref->arrays["train.grad." + block->name] = std::move(compact);
    ref->table_rows = std::move(rows);
  }
  field.ZeroGrad();

  const DropoutMode mc = DropoutMode::FixedPass(ref->mc_seed);
  field.Forward(pos, dir, n, mc, &out, ws.get());
  StoreOutput("mc", out, ref);
  std::vector<float> sigma(n), beta(n);
  field.DensityAndBeta(pos, n, mc, sigma.data(), beta.data());
  ref->arrays["mc.density.sigma"] = std::move(sigma);
  ref->arrays["mc.density.beta"] = std::move(beta);
}

void WriteFieldReference(const FieldReference& ref, const std::filesystem::path& path) {
  Json header{{"config", ref.config},
              {"seed", ref.seed},
              {"annealing", ref.annealing},
              {"train_seed", ref.train_seed},
              {"mc_seed", ref.mc_seed},
              {"table_rows", ref.table_rows.size()}};
  Json arrays = Json::array();
  for (const auto& [name, values] : ref.arrays)
    arrays.push_back(Json{{"name", name}, {"count", values.size()}});
  header["arrays"] = arrays;
  std::string bytes = std::string(kMagic) + "\n" + header.dump() + "\n";
  auto append = [&](const void* data, size_t size) {
    bytes.append(static_cast<const char*>(data), size);
  };
  for (const auto& [name, values] : ref.arrays) append(values.data(), values.size() * 4);
  append(ref.table_rows.data(), ref.table_rows.size() * 4);
  WriteFileAtomic(path, bytes);
}

FieldReference ReadFieldReference(const std::filesystem::path& path) {
  const std::string bytes = ReadFileToString(path);
  const std::string where = path.string();
  const size_t line1 = bytes.find('\n');
  if (line1 == std::string::npos || bytes.compare(0, line1, kMagic) != 0)
    throw UserError(where, "not a field reference file", "", std::string("a first line ") + kMagic);
  const size_t line2 = bytes.find('\n', line1 + 1);
  if (line2 == std::string::npos) throw UserError(where, "the header line is cut off");
  Json header;
  try {
    header = Json::parse(bytes.substr(line1 + 1, line2 - line1 - 1));
  } catch (const Json::exception& e) {
    throw UserError(where, std::string("the header is not JSON: ") + e.what());
  }
  FieldReference ref;
  const std::string ctx = where + ": header";
  ref.config = JsonGet<Json>(header, "config", ctx, "a field config");
  ref.seed = JsonGet<uint64_t>(header, "seed", ctx, "an integer");
  ref.annealing = JsonGet<float>(header, "annealing", ctx, "a number");
  ref.train_seed = JsonGet<uint64_t>(header, "train_seed", ctx, "an integer");
  ref.mc_seed = JsonGet<uint64_t>(header, "mc_seed", ctx, "an integer");
  const uint64_t rows = JsonGet<uint64_t>(header, "table_rows", ctx, "an integer");
  size_t offset = line2 + 1;
  auto take = [&](void* dst, uint64_t count, const std::string& name) {
    if (count > (bytes.size() - offset) / 4)
      throw UserError(where, "the file is shorter than its header says", name,
                      std::to_string(count) + " values");
    std::memcpy(dst, bytes.data() + offset, count * 4);
    offset += count * 4;
  };
  for (const Json& a : JsonGet<Json>(header, "arrays", ctx, "a list of arrays")) {
    const std::string name = JsonGet<std::string>(a, "name", ctx + ": arrays", "a string");
    const uint64_t count = JsonGet<uint64_t>(a, "count", ctx + ": arrays", "an integer");
    std::vector<float>& values = ref.arrays[name];
    if (count > bytes.size()) throw UserError(where, "array too long", name, "a shorter array");
    values.resize(count);
    take(values.data(), count, name);
  }
  if (rows > bytes.size()) throw UserError(where, "too many table rows", std::to_string(rows));
  ref.table_rows.resize(rows);
  take(ref.table_rows.data(), rows, "table rows");
  if (offset != bytes.size())
    throw UserError(where, "extra bytes after the arrays", std::to_string(bytes.size() - offset),
                    "none");
  for (const char* input : {"positions", "directions", "d_sigma", "d_rgb", "d_beta"})
    if (!ref.arrays.count(input)) throw UserError(where, "missing array", input);
  const int64_t n = ref.NumSamples();
  if (ref.arrays["directions"].size() != 3 * size_t(n) || ref.arrays["d_sigma"].size() != size_t(n) ||
      ref.arrays["d_rgb"].size() != 3 * size_t(n) || ref.arrays["d_beta"].size() != size_t(n))
    throw UserError(where, "the input arrays disagree in length");
  return ref;
}

std::vector<ReferenceDifference> CompareFieldReferences(const FieldReference& expected,
                                                        const FieldReference& actual) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<ReferenceDifference> result;
  for (const auto& [name, want] : expected.arrays) {
    if (IsInput(name)) continue;
    ReferenceDifference d;
    d.name = name;
    const auto it = actual.arrays.find(name);
    if (it == actual.arrays.end() || it->second.size() != want.size()) {
      d.relative = kInf;
      result.push_back(d);
      continue;
    }
    const std::vector<float>& got = it->second;
    d.count = static_cast<int64_t>(want.size());
    for (size_t i = 0; i < want.size(); ++i) {
      const double diff = std::abs(double(got[i]) - double(want[i]));
      d.max_abs_diff = std::max(d.max_abs_diff, std::isnan(diff) ? kInf : diff);
      d.max_abs_ref = std::max(d.max_abs_ref, std::abs(double(want[i])));
    }
    d.relative = d.max_abs_diff == 0 ? 0.0
                 : d.max_abs_ref > 0 ? d.max_abs_diff / d.max_abs_ref
                                     : kInf;
    result.push_back(d);
  }
  ReferenceDifference rows;
  rows.name = "train.grad.rows";
  rows.count = static_cast<int64_t>(expected.table_rows.size());
  rows.relative = expected.table_rows == actual.table_rows ? 0.0 : kInf;
  rows.max_abs_diff = std::abs(double(expected.table_rows.size()) - double(actual.table_rows.size()));
  result.push_back(rows);
  return result;
}

}  // namespace plantnerf
