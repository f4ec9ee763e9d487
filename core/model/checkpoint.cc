#include "core/model/checkpoint.h"

#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "core/util/check.h"
#include "core/util/file.h"

namespace plantnerf::model {
namespace {

constexpr char kMagic[8] = {'P', 'N', 'C', 'K', 'P', 'T', '\0', '\1'};
constexpr uint32_t kVersion = 1;

uint64_t Fnv1a(const char* data, size_t n) {
  uint64_t h = 1469598103934665603ULL;
  for (size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ULL;
  }
  return h;
}

class Writer {
 public:
  template <typename T>
  void Pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const char* p = reinterpret_cast<const char*>(&v);
    out_.append(p, sizeof(T));
  }
  void String(const std::string& s) {
    Pod<uint64_t>(s.size());
    out_.append(s);
  }
  template <typename T>
  void Vector(const std::vector<T>& v) {
    Pod<uint64_t>(v.size());
    out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(const std::string& bytes, std::string where) : bytes_(bytes), where_(std::move(where)) {}
  template <typename T>
  T Pod() {
    Need(sizeof(T));
    T v;
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string String() {
    const uint64_t n = Pod<uint64_t>();
    Need(n);
    std::string s = bytes_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  template <typename T>
  std::vector<T> Vector() {
    const uint64_t n = Pod<uint64_t>();
    if (n > bytes_.size() / sizeof(T)) Truncated();
    Need(n * sizeof(T));
    std::vector<T> v(n);
    std::memcpy(v.data(), bytes_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
    return v;
  }
  size_t pos() const { return pos_; }

 private:
  void Need(uint64_t n) {
    if (n > bytes_.size() - pos_) Truncated();
  }
  [[noreturn]] void Truncated() {
    throw UserError(where_, "checkpoint is truncated or corrupt", fmt::format("{} bytes", bytes_.size()),
                    "a complete checkpoint written by plantnerf train");
  }
  const std::string& bytes_;
  std::string where_;
  size_t pos_ = 0;
};

}  // namespace

void WriteCheckpoint(const std::filesystem::path& path, const Checkpoint& c) {
  THROW_CHECK_EQ(c.values.size(), c.block_names.size());
  Writer w;
  w.bytes().append(kMagic, sizeof(kMagic));
  w.Pod(kVersion);
  w.String(c.config.dump());
  w.Pod(c.step);
  w.Pod(c.rng.state);
  w.Pod(c.rng.inc);
  w.Pod(c.rng.cached_normal);
  w.Pod<uint8_t>(c.rng.has_cached_normal ? 1 : 0);
  w.Pod(c.lr_scale);
  w.Pod(c.rollbacks);
  w.Pod(c.best_heldout_psnr);
  w.Pod(c.evals_since_best);
  w.Pod(c.adam_step);
  w.Pod<uint64_t>(c.block_names.size());
  const bool has_moments = !c.adam_m.empty();
  w.Pod<uint8_t>(has_moments ? 1 : 0);
  for (size_t b = 0; b < c.block_names.size(); ++b) {
    w.String(c.block_names[b]);
    w.Vector(c.values[b]);
    if (has_moments) {
      w.Vector(c.adam_m.at(b));
      w.Vector(c.adam_v.at(b));
    }
  }
  w.Vector(c.grid.ema);
  w.Vector(c.grid.bits);
  w.Pod(c.grid.num_updates);
  const uint64_t checksum = Fnv1a(w.bytes().data(), w.bytes().size());
  w.Pod(checksum);
  WriteFileAtomic(path, w.bytes());
}

Checkpoint ReadCheckpoint(const std::filesystem::path& path) {
  RequireFile(path, "checkpoint");
  const std::string bytes = ReadFileToString(path);
  const std::string where = path.string();
  if (bytes.size() < sizeof(kMagic) + 12 || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    throw UserError(where, "not a plantnerf checkpoint (wrong magic)", "",
                    "a checkpoint written by plantnerf train");
  }
  uint64_t stored;
  std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
  if (stored != Fnv1a(bytes.data(), bytes.size() - 8)) {
    throw UserError(where, "checkpoint checksum mismatch (the file is corrupt or truncated)");
  }
  Reader r(bytes, where);
  for (size_t i = 0; i < sizeof(kMagic); ++i) r.Pod<char>();
  const uint32_t version = r.Pod<uint32_t>();
  if (version != kVersion) {
    throw UserError(where, "unsupported checkpoint version", std::to_string(version),
                    std::to_string(kVersion));
  }
  Checkpoint c;
  try {
    c.config = Json::parse(r.String());
  } catch (const Json::exception& e) {
    throw UserError(where, std::string("the config inside the checkpoint is not JSON: ") + e.what());
  }
  c.step = r.Pod<int64_t>();
  c.rng.state = r.Pod<uint64_t>();
  c.rng.inc = r.Pod<uint64_t>();
  c.rng.cached_normal = r.Pod<double>();
  c.rng.has_cached_normal = r.Pod<uint8_t>() != 0;
  c.lr_scale = r.Pod<double>();
  c.rollbacks = r.Pod<int32_t>();
  c.best_heldout_psnr = r.Pod<double>();
  c.evals_since_best = r.Pod<int32_t>();
  c.adam_step = r.Pod<int64_t>();
  const uint64_t blocks = r.Pod<uint64_t>();
  const bool has_moments = r.Pod<uint8_t>() != 0;
  if (blocks > 4096) throw UserError(where, "checkpoint is corrupt (block count)", std::to_string(blocks));
  for (uint64_t b = 0; b < blocks; ++b) {
    c.block_names.push_back(r.String());
    c.values.push_back(r.Vector<float>());
    if (has_moments) {
      c.adam_m.push_back(r.Vector<float>());
      c.adam_v.push_back(r.Vector<float>());
    }
  }
  c.grid.ema = r.Vector<float>();
  c.grid.bits = r.Vector<uint64_t>();
  c.grid.num_updates = r.Pod<int64_t>();
  if (r.pos() + 8 != bytes.size()) throw UserError(where, "checkpoint has trailing bytes");
  return c;
}

Json SceneBoxToJson(const SceneBox& box) {
  return Json{{"min_in_world", {box.min_in_world.x(), box.min_in_world.y(), box.min_in_world.z()}},
              {"scale", box.scale}};
}

SceneBox SceneBoxFromJson(const Json& j, const std::string& context) {
  SceneBox box;
  const auto lo = JsonGet<std::vector<float>>(j, "min_in_world", context, "an array of 3 numbers");
  if (lo.size() != 3) throw UserError(context + ": min_in_world", "wrong length", std::to_string(lo.size()), "3");
  box.min_in_world = Eigen::Vector3f(lo[0], lo[1], lo[2]);
  box.scale = static_cast<float>(JsonGetFinite(j, "scale", context));
  if (!(box.scale > 0)) throw UserError(context + ": scale", "must be > 0", fmt::format("{}", box.scale));
  return box;
}

ModelView LoadedModel::View() const {
  ModelView v;
  v.field = field.get();
  v.coarse_field = coarse_field.get();
  v.grid = grid.get();
  v.box = box;
  v.sampling = sampling;
  v.beta_min = JsonGetOr<float>(config.at("field"), "beta_min", 1e-3f, "field", "a number");
  for (int c = 0; c < 3; ++c) v.background[c] = background[c];
  return v;
}

LoadedModel ModelFromCheckpoint(const Checkpoint& checkpoint) {
  const std::string ctx = "checkpoint config";
  LoadedModel m;
  m.config = checkpoint.config;
  m.step = checkpoint.step;
  m.field = MakeField(JsonGet<Json>(m.config, "field", ctx, "a field config"));
  if (m.config.contains("coarse_field") && !m.config.at("coarse_field").is_null()) {
    m.coarse_field = MakeField(m.config.at("coarse_field"));
  }
  m.grid = std::make_unique<OccupancyGrid>(
      OccupancyGridOptions::FromJson(m.config.value("occupancy", Json::object()), ctx + ": occupancy"));
  if (!checkpoint.grid.ema.empty()) m.grid->SetState(checkpoint.grid);
  m.box = SceneBoxFromJson(JsonGet<Json>(m.config, "scene_box", ctx, "a scene box"), ctx + ": scene_box");
  m.sampling = SamplingOptions::FromJson(m.config.value("sampling", Json::object()), ctx + ": sampling");
  if (m.config.contains("training") && m.config["training"].contains("background")) {
    const auto bg = m.config["training"]["background"].get<std::vector<float>>();
    for (int c = 0; c < 3 && c < static_cast<int>(bg.size()); ++c) m.background[c] = bg[c];
  }
  std::vector<ParameterBlock*> blocks = m.field->Parameters();
  if (m.coarse_field) {
    for (ParameterBlock* b : m.coarse_field->Parameters()) blocks.push_back(b);
  }
  if (blocks.size() != checkpoint.values.size()) {
    throw UserError(ctx, "the checkpoint's parameter blocks do not match its config",
                    std::to_string(checkpoint.values.size()), std::to_string(blocks.size()));
  }
  for (size_t b = 0; b < blocks.size(); ++b) {
    if (blocks[b]->values.size() != checkpoint.values[b].size()) {
      throw UserError(ctx, "parameter block " + blocks[b]->name + " has the wrong size",
                      std::to_string(checkpoint.values[b].size()),
                      std::to_string(blocks[b]->values.size()));
    }
    blocks[b]->values = checkpoint.values[b];
  }
  return m;
}

}  // namespace plantnerf::model
