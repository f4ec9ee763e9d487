#include "core/train/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include <fmt/format.h>

#include "core/train/train_step.h"
#include "core/field/dual_head_field.h"
#include "core/field/encoding.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "core/util/logging.h"

namespace plantnerf::train {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kLogHeader =
    "step,elapsed_s,loss,train_psnr,heldout_psnr,learning_rate,samples_per_ray,"
    "samples_per_second,occupied_fraction";



}  // namespace

Json ApplyCapacityRule(const Json& field_config, const model::TrainingData& data) {
  Json out = field_config;
  if (out.value("otype", std::string("HashGridField")) != "HashGridField") return out;
  const double footprint = data.MedianPixelFootprintInUnitBox();
  const double pixels_across = footprint > 0 ? 1.0 / footprint : 4096.0;
  const int max_resolution = static_cast<int>(std::clamp(std::round(pixels_across), 64.0, 4096.0));
  const int log2_table = static_cast<int>(std::clamp(
      std::ceil(std::log2(2.0 * max_resolution * static_cast<double>(max_resolution))), 15.0, 20.0));
  if (!out.contains("encoding") || !out["encoding"].is_object()) out["encoding"] = Json::object();
  // The preset's own values are checked before the rule replaces them (a log2_hashmap_size of 40
  // used to be overridden without a word), and a replaced value is said.
  HashGridOptions::FromJson(out["encoding"], "preset: field.encoding");
  for (const auto& [key, value] : {std::pair<const char*, int>{"log2_hashmap_size", log2_table},
                                   std::pair<const char*, int>{"max_resolution", max_resolution}}) {
    if (out["encoding"].contains(key) && out["encoding"][key] != Json(value)) {
      LogInfo("capacity rule (training.auto_capacity): field.encoding.{} {} -> {}", key,
              out["encoding"][key].dump(), value);
    }
  }
  const int base = out["encoding"].value("base_resolution", 16);
  out["encoding"]["max_resolution"] = std::max(max_resolution, base + 1);
  out["encoding"]["log2_hashmap_size"] = log2_table;
  return out;
}

Json ResolveRunConfig(const Json& preset, const Json& overrides, const model::TrainingData& data) {
  const std::string name = preset.value("name", std::string("preset"));
  Json config = preset;
  TrainOptions options;
  options.preset = name;
  options.UpdateFromJson(preset.value("training", Json::object()), name + ": training");
  options.UpdateFromJson(overrides, "command line");
  std::string error;
  if (!options.IsValid(&error)) throw UserError(name + ": training", error);
  config["training"] = options.ToJson();
  const model::SamplingOptions sampling =
      model::SamplingOptions::FromJson(preset.value("sampling", Json::object()), name + ": sampling");
  config["sampling"] = sampling.ToJson();
  config["occupancy"] =
      OccupancyGridOptions::FromJson(preset.value("occupancy", Json::object()), name + ": occupancy")
          .ToJson();
  if (!preset.contains("field")) throw UserError(name, "the preset has no \"field\" section");
  // A bad field config (not an object, a key of the wrong type) is a UserError naming the key
  // here, before the capacity rule reads it.
  (void)DualHeadConfig::FromJson(preset["field"]);
  config["field"] = options.auto_capacity ? ApplyCapacityRule(preset["field"], data) : preset["field"];
  if (sampling.Hierarchical()) {
    if (!config.contains("coarse_field")) {
      config["coarse_field"] = config["field"];
      config["coarse_field"]["dropout"] = 0.0;
    }
  } else {
    config.erase("coarse_field");
  }
  config["scene_box"] = model::SceneBoxToJson(data.scene_box());
  return config;
}

struct Trainer::Snapshot {
  int64_t step = 0;
  Rng::State rng;
  int64_t adam_step = 0;
  std::vector<std::vector<float>> values, m, v;
  OccupancyGrid::State grid;
  double best_heldout_psnr = kNaN;
  int evals_since_best = 0;
};

Trainer::Trainer(const Json& config, const model::TrainingData* data)
    : config_(config), data_(data), best_heldout_psnr_(kNaN), last_heldout_psnr_(kNaN) {
  THROW_CHECK(data_ != nullptr);
  const std::string ctx = "config";
  options_.UpdateFromJson(JsonGet<Json>(config_, "training", ctx, "training options"), "config: training");
  std::string error;
  if (!options_.IsValid(&error)) throw UserError("config: training", error);
  SetAnnealingFloor(0.0);  // a fresh run (LoadCheckpoint restores a resumed run's floor)
  pool_ = std::make_unique<ThreadPool>(options_.threads);
  field_ = MakeField(JsonGet<Json>(config_, "field", ctx, "a field config"), DeriveSeed(options_.seed, 101));
  field_->SetThreadPool(pool_.get());
  config_["field"] = field_->Config();
  sampling_ = model::SamplingOptions::FromJson(config_.value("sampling", Json::object()), "config: sampling");
  if (sampling_.Hierarchical()) {
    coarse_field_ = MakeField(JsonGet<Json>(config_, "coarse_field", ctx, "a field config"),
                              DeriveSeed(options_.seed, 102));
    coarse_field_->SetThreadPool(pool_.get());
    config_["coarse_field"] = coarse_field_->Config();
  }
  grid_ = std::make_unique<OccupancyGrid>(
      OccupancyGridOptions::FromJson(config_.value("occupancy", Json::object()), "config: occupancy"));
  adam_ = std::make_unique<Adam>(options_.adam);
  box_ = model::SceneBoxFromJson(JsonGet<Json>(config_, "scene_box", ctx, "a scene box"), "config: scene_box");
  beta_min_ = JsonGetOr<float>(config_["field"], "beta_min", 1e-3f, "config: field", "a number");
  rng_ = Rng(options_.seed, 7);
  step_runner_ = std::make_unique<TrainStep>(View());
}

Trainer::~Trainer() = default;

model::ModelView Trainer::View() const {
  model::ModelView v;
  v.field = field_.get();
  v.coarse_field = coarse_field_.get();
  v.grid = sampling_.Hierarchical() ? nullptr : grid_.get();
  v.box = box_;
  v.sampling = sampling_;
  v.beta_min = beta_min_;
  for (int c = 0; c < 3; ++c) v.background[c] = options_.background[c];
  return v;
}

void Trainer::SetIterations(int64_t iterations) {
  THROW_CHECK_GT(iterations, 0);
  THROW_CHECK_GE(iterations, step_);
  if (iterations == options_.iterations) return;
  // Levels that are on now stay on under the new total's (slower) annealing.
  if (step_ > 0) SetAnnealingFloor(AnnealingProgressAt(step_));
  options_.iterations = iterations;
  config_["training"]["iterations"] = iterations;
}

void Trainer::SetAnnealingFloor(double floor) {
  annealing_floor_ = floor;
  // Only a run whose total changed records it (configs of plain runs stay as they were).
  if (floor > 0) {
    config_["annealing_floor"] = floor;
  } else {
    config_.erase("annealing_floor");
  }
}

double Trainer::LearningRateAt(int64_t step) const { return options_.Schedule().At(step); }

double Trainer::AnnealingProgressAt(int64_t step) const {
  if (!options_.frequency_annealing) return 1.0;
  const double planned = std::min(1.0, static_cast<double>(step) /
                                           (options_.annealing_fraction * options_.iterations));
  return std::max(annealing_floor_, planned);
}

void Trainer::Pause() {
  std::lock_guard<std::mutex> lock(pause_mutex_);
  paused_ = true;
}

void Trainer::Resume() {
  {
    std::lock_guard<std::mutex> lock(pause_mutex_);
    paused_ = false;
  }
  pause_cv_.notify_all();
}

void Trainer::RequestStop() {
  stop_requested_ = true;
  Resume();
}

bool Trainer::IsPaused() const {
  std::lock_guard<std::mutex> lock(pause_mutex_);
  return paused_;
}

void Trainer::WaitWhilePaused() {
  std::unique_lock<std::mutex> lock(pause_mutex_);
  pause_cv_.wait(lock, [this] { return !paused_ || stop_requested_; });
}

std::vector<ParameterBlock*> Trainer::AllBlocks() {
  std::vector<ParameterBlock*> blocks = field_->Parameters();
  if (coarse_field_) {
    for (ParameterBlock* b : coarse_field_->Parameters()) blocks.push_back(b);
  }
  return blocks;
}

bool Trainer::ParametersFinite() {
  for (ParameterBlock* b : AllBlocks()) {
    for (float x : b->values) {
      if (!std::isfinite(x)) return false;
    }
  }
  return true;
}

void Trainer::TakeSnapshot() {
  if (!snapshot_) snapshot_ = std::make_unique<Snapshot>();
  Snapshot& s = *snapshot_;
  s.step = step_;
  s.rng = rng_.GetState();
  s.adam_step = adam_->step();
  s.m = adam_->first_moments();
  s.v = adam_->second_moments();
  s.values.clear();
  for (ParameterBlock* b : AllBlocks()) s.values.push_back(b->values);
  s.grid = grid_->GetState();
  s.best_heldout_psnr = best_heldout_psnr_;
  s.evals_since_best = evals_since_best_;
}

void Trainer::RestoreSnapshot() {
  THROW_CHECK(snapshot_ != nullptr);
  const Snapshot& s = *snapshot_;
  step_ = s.step;
  rng_.SetState(s.rng);
  adam_->SetState(s.adam_step, s.m, s.v);
  const auto blocks = AllBlocks();
  for (size_t i = 0; i < blocks.size(); ++i) blocks[i]->values = s.values[i];
  field_->ZeroGrad();
  if (coarse_field_) coarse_field_->ZeroGrad();
  grid_->SetState(s.grid);
  best_heldout_psnr_ = s.best_heldout_psnr;
  evals_since_best_ = s.evals_since_best;
}

double Trainer::EvaluatePsnr(bool heldout, int64_t n) {
  model::RayBatch rays;
  data_->FixedRays(heldout, n, DeriveSeed(options_.seed, heldout ? 9001 : 9002), &rays);
  if (rays.size() == 0) return kNaN;
  model::RenderResult result;
  model::ModelView view = View();
  view.background_per_ray = rays.background.empty() ? nullptr : rays.background.data();
  model::RenderRays(view, rays.origins.data(), rays.directions.data(), rays.size(), DropoutMode::Off(),
             &result, pool_.get());
  double sq = 0;
  for (size_t i = 0; i < rays.rgb.size(); ++i) {
    const double d = static_cast<double>(result.rgb[i]) - rays.rgb[i];
    sq += d * d;
  }
  return model::PsnrFromMse(sq / static_cast<double>(rays.rgb.size()));
}

model::Checkpoint Trainer::MakeCheckpoint() const {
  model::Checkpoint c;
  c.config = config_;
  c.step = step_;
  c.rng = rng_.GetState();
  c.lr_scale = lr_scale_;
  c.rollbacks = rollbacks_;
  c.best_heldout_psnr = best_heldout_psnr_;
  c.evals_since_best = evals_since_best_;
  c.adam_step = adam_->step();
  auto* self = const_cast<Trainer*>(this);
  for (ParameterBlock* b : self->AllBlocks()) {
    c.block_names.push_back(b->name);
    c.values.push_back(b->values);
  }
  c.adam_m = adam_->first_moments();
  c.adam_v = adam_->second_moments();
  c.grid = grid_->GetState();
  return c;
}

void Trainer::SaveCheckpoint(const std::filesystem::path& path) const {
  model::WriteCheckpoint(path, MakeCheckpoint());
}

void Trainer::ApplyCheckpoint(const model::Checkpoint& c, const std::string& where) {
  if (c.config.value("field", Json()) != config_["field"] ||
      c.config.value("coarse_field", Json()) != config_.value("coarse_field", Json())) {
    throw UserError(where, "the checkpoint was trained with a different field config", "",
                    "the same preset and capacity (or start a new run)");
  }
  const auto blocks = AllBlocks();
  if (c.values.size() != blocks.size()) {
    throw UserError(where, "parameter block count does not match", std::to_string(c.values.size()),
                    std::to_string(blocks.size()));
  }
  for (size_t i = 0; i < blocks.size(); ++i) {
    if (c.values[i].size() != blocks[i]->values.size()) {
      throw UserError(where, "parameter block " + blocks[i]->name + " has the wrong size");
    }
    blocks[i]->values = c.values[i];
  }
  field_->ZeroGrad();
  if (coarse_field_) coarse_field_->ZeroGrad();
  step_ = c.step;
  rng_.SetState(c.rng);
  lr_scale_ = c.lr_scale;
  rollbacks_ = c.rollbacks;
  best_heldout_psnr_ = c.best_heldout_psnr;
  evals_since_best_ = c.evals_since_best;
  if (c.adam_m.empty()) {
    adam_ = std::make_unique<Adam>(options_.adam);
  } else {
    adam_->SetState(c.adam_step, c.adam_m, c.adam_v);
  }
  if (!c.grid.ema.empty()) grid_->SetState(c.grid);
  snapshot_.reset();
  // The checkpoint's total and annealing floor, then this trainer's total (SetIterations).
  const int64_t new_iterations = options_.iterations;
  const int64_t old_iterations = JsonGetOr<int64_t>(c.config.value("training", Json::object()),
                                                    "iterations", new_iterations, where,
                                                    "an integer");
  if (new_iterations < step_) {
    throw UserError(where,
                    fmt::format("the checkpoint has done {} steps of a run of {}, more than the new "
                                "total",
                                step_, old_iterations),
                    std::to_string(new_iterations),
                    fmt::format("iterations ≥ {} to continue it, or a new run that does not resume",
                                step_));
  }
  options_.iterations = std::max<int64_t>(1, old_iterations);
  SetAnnealingFloor(JsonGetOr<double>(c.config, "annealing_floor", 0.0, where, "a number"));
  SetIterations(new_iterations);
  if (new_iterations != old_iterations) {
    LogInfo("{}: step {} of a run of {} goes on as a run of {}: learning rate {:.3g}, annealing "
            "{:.2f}",
            where, step_, old_iterations, new_iterations, LearningRateAt(step_),
            AnnealingProgressAt(step_));
  }
}

void Trainer::LoadCheckpoint(const std::filesystem::path& path) {
  ApplyCheckpoint(model::ReadCheckpoint(path), path.string());
  // Keep the log rows up to the checkpoint's step.
  log_rows_.clear();
  if (!log_path_.empty() && std::filesystem::exists(log_path_)) {
    std::istringstream in(ReadFileToString(log_path_));
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      if (std::stoll(line.substr(0, line.find(','))) <= step_) log_rows_.push_back(line);
    }
  }
}

void Trainer::WriteLog() const {
  if (log_path_.empty()) return;
  std::string text = std::string(kLogHeader) + "\n";
  for (const auto& row : log_rows_) text += row + "\n";
  WriteFileAtomic(log_path_, text);
}

}  // namespace plantnerf::train
