#include "ui/live_training.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>

#include "core/model/model_loading.h"
#include "core/pipeline/train_stage.h"
#include "core/project/layout.h"
#include "core/train/trainer.h"
#include "core/util/check.h"
#include "core/util/json.h"
#include "core/util/logging.h"
#include "core/util/threads.h"
#include "ui/project_training.h"

namespace plantnerf::ui {

std::shared_ptr<const ModelSnapshot> LoadModelSnapshot(const std::filesystem::path& checkpoint) {
  model::TrainedModel trained = model::LoadTrainedModel(checkpoint, nullptr, false);
  auto snap = std::make_shared<ModelSnapshot>();
  snap->view = trained.model.View();
  snap->field = std::move(trained.model.field);
  snap->coarse_field = std::move(trained.model.coarse_field);
  snap->grid = std::move(trained.model.grid);
  snap->step = trained.model.step;
  snap->version = 1;
  return snap;
}

bool LiveTrainingOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (iterations < 0) return fail(fmt::format("iterations must be >= 0, got {}", iterations));
  if (!(time_budget_s >= 0))
    return fail(fmt::format("time_budget_s must be >= 0, got {}", time_budget_s));
  if (threads < 0) return fail(fmt::format("threads must be >= 0, got {}", threads));
  if (nice < 0 || nice > 19) return fail(fmt::format("nice must be in [0, 19], got {}", nice));
  if (log_interval < 1) return fail(fmt::format("log_interval must be >= 1, got {}", log_interval));
  if (downscale < 0) return fail(fmt::format("downscale must be >= 0, got {}", downscale));
  if (holdout_every < -1)
    return fail(fmt::format("holdout_every must be >= -1, got {}", holdout_every));
  if (!background.empty() && background.size() != 3)
    return fail(fmt::format("background must be r, g, b, got {} values", background.size()));
  for (double c : background) {
    if (!(c >= 0 && c <= 1)) return fail(fmt::format("background value {} not in [0, 1]", c));
  }
  return true;
}

LiveTraining::~LiveTraining() {
  Stop();
  Wait();
}

bool LiveTraining::Launch(std::function<void()> body, std::string* error) {
  if (running_.load()) {
    if (error) *error = "a training run is still going";
    return false;
  }
  if (thread_.joinable()) thread_.join();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_ = LiveTrainingStats();
    stats_.running = true;
    stats_.loading = true;
    stop_requested_ = false;
    pause_requested_ = false;
    published_.reset();
    snapshots_.clear();
  }
  running_ = true;
  thread_ = std::thread([this, body = std::move(body)]() {
    try {
      body();
    } catch (const std::exception& e) {
      LogError("live training: {}", e.what());
      std::lock_guard<std::mutex> lock(mutex_);
      stats_.message = std::string("failed: ") + e.what();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      trainer_ = nullptr;
      stats_.running = false;
      stats_.loading = false;
      stats_.paused = false;
      stats_.finished = true;
    }
    running_ = false;
  });
  return true;
}

bool LiveTraining::Start(const std::filesystem::path& project, const LiveTrainingOptions& options,
                         std::string* error) {
  if (!options.IsValid(error)) return false;
  return Launch(
      [this, project, options]() {
        NiceThisThread(options.nice);
        // The same set-up as `plantnerf train` (preset + overrides, training views, resolved
        // config with its "data" section), with the options the project was trained with.
        std::string source;
        const pipeline::TrainStageOptions stage = LiveStageOptions(project, options, &source);
        LogInfo("live training: {} ({})", stage.Overrides(options.threads).dump(),
                source.empty() ? "the project records no options" : "as recorded in " + source);
        pipeline::PreparedTraining prepared =
            pipeline::PrepareTraining(project, stage, options.threads);
        const project::ProjectPaths& paths = prepared.paths;
        const model::TrainingData& data = *prepared.data;
        Json& config = prepared.config;
        config["training"]["log_interval"] = options.log_interval;
        config["training"]["heldout_image_eval"] = options.final_image_eval;
        LogInfo("live training: {} views from {}", data.views().size(), paths.dataset.string());
        train::Trainer trainer(config, &data);
        trainer.SetSsimFunction(pipeline::HeldoutSsimFunction());
        if (options.write_outputs) {  // before LoadCheckpoint: it keeps the log rows up to its step
          trainer.SetCheckpointPath(paths.checkpoint);
          trainer.SetLogPath(paths.log);
        }
        if (options.resume && std::filesystem::exists(paths.checkpoint)) {
          trainer.LoadCheckpoint(paths.checkpoint);
          LogInfo("live training: resuming from step {}", trainer.step());
        }
        if (options.write_outputs) WriteJsonFile(paths.config, trainer.config());
        RunTrainer(&trainer, options,
                   options.write_outputs ? paths.summary : std::filesystem::path());
      },
      error);
}

bool LiveTraining::StartWithData(std::shared_ptr<const model::TrainingData> data,
                                 const Json& config, const LiveTrainingOptions& options,
                                 std::string* error) {
  if (!options.IsValid(error)) return false;
  if (!data) {
    if (error) *error = "no training data";
    return false;
  }
  return Launch(
      [this, data, config, options]() {
        NiceThisThread(options.nice);
        Json c = config;
        c["training"]["log_interval"] = options.log_interval;
        c["training"]["heldout_image_eval"] = options.final_image_eval;
        train::Trainer trainer(c, data.get());
        trainer.SetSsimFunction(pipeline::HeldoutSsimFunction());
        RunTrainer(&trainer, options, {});
      },
      error);
}

void LiveTraining::RunTrainer(train::Trainer* trainer, const LiveTrainingOptions& /*options*/,
                              const std::filesystem::path& summary_path) {
  trainer->SetIterationCallback([this, trainer](const train::IterationInfo& info) {
    PublishSnapshot(trainer);
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.step = info.step;
    stats_.total_steps = info.total_steps;
    stats_.elapsed_s = info.elapsed_s;
    stats_.iterations_per_second = info.iterations_per_second;
    stats_.loss = info.loss;
    stats_.train_psnr = info.train_psnr;
    stats_.heldout_psnr = info.heldout_psnr;
    stats_.curve_step.push_back(static_cast<float>(info.step));
    stats_.curve_loss.push_back(static_cast<float>(info.loss));
    stats_.curve_psnr.push_back(static_cast<float>(info.train_psnr));
  });
  {
    std::lock_guard<std::mutex> lock(mutex_);
    trainer_ = trainer;
    stats_.loading = false;
    stats_.total_steps = trainer->options().iterations;
    if (stop_requested_) trainer->RequestStop();
    if (pause_requested_) {
      trainer->Pause();
      stats_.paused = true;
    }
  }
  PublishSnapshot(trainer);  // the initial field, so the preview has something at once
  const train::TrainSummary summary = trainer->Run();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    trainer_ = nullptr;  // Run() has returned: no more Pause/Stop on it
    stats_.step = trainer->step();
    stats_.elapsed_s = summary.seconds;
    stats_.iterations_per_second = summary.iterations_per_second;
    stats_.run_iterations_per_second = summary.iterations_per_second;
    stats_.summary = summary;
  }
  PublishSnapshot(trainer);
  if (!summary_path.empty()) {
    Json j = summary.ToJson();
    j["preset"] = trainer->config().value("name", std::string());
    j["source"] = "plantnerf-viewer (in-process)";
    WriteJsonFile(summary_path, j);
  }
  LogInfo("live training: {}", summary.BriefReport());
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.message = summary.BriefReport();
}

void LiveTraining::PublishSnapshot(train::Trainer* trainer) {
  std::shared_ptr<ModelSnapshot> target;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& s : snapshots_) {
      // Held only by this list: nobody reads it, and nobody can start to (only published_ is
      // handed out, under the mutex).
      if (s != published_ && s.use_count() == 1) {
        target = s;
        break;
      }
    }
    if (!target && snapshots_.size() < 3) {
      target = std::make_shared<ModelSnapshot>();
      snapshots_.push_back(target);
    }
  }
  if (!target) return;  // every copy is being read: skip this one
  if (!target->field) {
    target->field = MakeField(trainer->field().Config());
    if (trainer->coarse_field())
      target->coarse_field = MakeField(trainer->coarse_field()->Config());
    target->grid = std::make_unique<OccupancyGrid>(trainer->occupancy_grid().options());
  }
  CopyParameters(trainer->field(), *target->field);
  if (trainer->coarse_field()) CopyParameters(*trainer->coarse_field(), *target->coarse_field);
  target->grid->SetState(trainer->occupancy_grid().GetState());
  // The trainer's own annealing at this step (with a resumed run's floor).
  const float progress = static_cast<float>(trainer->AnnealingProgressAt(trainer->step()));
  target->field->SetFrequencyAnnealing(progress);
  if (target->coarse_field) target->coarse_field->SetFrequencyAnnealing(progress);
  target->view = trainer->View();
  target->view.field = target->field.get();
  target->view.coarse_field = target->coarse_field.get();
  if (target->view.grid) target->view.grid = target->grid.get();
  target->step = trainer->step();
  std::lock_guard<std::mutex> lock(mutex_);
  target->version = next_version_++;
  published_ = target;
  stats_.snapshot_version = target->version;
}

void LiveTraining::Pause() {
  std::lock_guard<std::mutex> lock(mutex_);
  pause_requested_ = true;
  if (trainer_) trainer_->Pause();
  if (running_) stats_.paused = true;
}

void LiveTraining::Resume() {
  std::lock_guard<std::mutex> lock(mutex_);
  pause_requested_ = false;
  if (trainer_) trainer_->Resume();
  stats_.paused = false;
}

void LiveTraining::Stop() {
  std::lock_guard<std::mutex> lock(mutex_);
  stop_requested_ = true;
  if (trainer_) {
    trainer_->RequestStop();
    trainer_->Resume();  // a paused loop must wake to see the stop
  }
}

void LiveTraining::Wait() {
  if (thread_.joinable()) thread_.join();
}

LiveTrainingStats LiveTraining::Stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

std::shared_ptr<const ModelSnapshot> LiveTraining::Snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return published_;
}

}  // namespace plantnerf::ui
