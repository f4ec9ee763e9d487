#include "render/synth_job.h"

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

#include "core/io/dataset.h"
#include "core/io/mesh_io.h"
#include "core/io/transforms_json.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "core/util/logging.h"
#include "core/util/rng.h"

namespace plantnerf::render {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

std::string FrameName(int i) { return fmt::format("{:05d}.png", i); }

void WritePng(const fs::path& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", image, bytes, {cv::IMWRITE_PNG_COMPRESSION, 1})) {
    throw UserError(path.string(), "cannot encode PNG");
  }
  WriteFileAtomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

// Encodes frames on a worker thread while the GL thread renders the next ones.
class FrameWriter {
 public:
  FrameWriter(const SynthJobOptions& options, const fs::path& out, int width, int height, double fps)
      : options_(options), out_(out) {
    if (options.write_video) {
      video_file_ = std::make_unique<AtomicFile>(out / "video.mp4");
      for (const char* codec : {"avc1", "mp4v"}) {
        const int fourcc = cv::VideoWriter::fourcc(codec[0], codec[1], codec[2], codec[3]);
        video_.open(video_file_->temp_path().string(), cv::CAP_FFMPEG, fourcc, fps, cv::Size(width, height));
        if (video_.isOpened()) {
          codec_ = codec;
          break;
        }
      }
      if (!video_.isOpened()) {
        throw UserError((out / "video.mp4").string(), "OpenCV cannot open an MP4 video writer (FFMPEG backend)",
                        "", "OpenCV built with FFMPEG (Debian libopencv-videoio with libavcodec)");
      }
    }
    worker_ = std::thread([this] { Loop(); });
  }
  ~FrameWriter() {
    if (worker_.joinable()) Finish();
  }

  // Queues a frame (blocks while the queue is full). Rethrows a writer error.
  void Push(int index, SynthFrame frame) {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_space_.wait(lock, [&] { return queue_.size() < 4 || error_; });
    if (error_) std::rethrow_exception(error_);
    queue_.emplace_back(index, std::move(frame));
    cv_items_.notify_one();
  }

  // Waits for every queued frame and closes the video. Returns the codec used.
  std::string Finish() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
      cv_items_.notify_one();
    }
    worker_.join();
    if (error_) std::rethrow_exception(error_);
    if (options_.write_video) {
      video_.release();
      video_file_->Commit();
    }
    return codec_;
  }

 private:
  void Loop() {
    while (true) {
      std::pair<int, SynthFrame> item;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        cv_items_.wait(lock, [&] { return !queue_.empty() || done_; });
        if (queue_.empty()) return;
        item = std::move(queue_.front());
        queue_.pop_front();
        cv_space_.notify_one();
      }
      try {
        Write(item.first, item.second);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        error_ = std::current_exception();
        cv_space_.notify_all();
        return;
      }
    }
  }

  void Write(int index, SynthFrame& f) {
    cv::Mat rgb(f.height, f.width, CV_8UC3, f.rgb.data());
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    if (options_.write_images) WritePng(out_ / "images" / FrameName(index), bgr);
    if (options_.write_video) video_.write(bgr);
    if (options_.write_masks && !f.labels.empty()) {
      WritePng(out_ / "masks" / FrameName(index), cv::Mat(f.height, f.width, CV_8UC1, f.labels.data()));
    }
    if (options_.write_coverage && !f.coverage.empty()) {
      WritePng(out_ / "coverage" / FrameName(index),
               cv::Mat(f.height, f.width, CV_8UC1, f.coverage.data()));
    }
    if (options_.write_depth && !f.depth.empty()) {
      cv::Mat depth(f.height, f.width, CV_16UC1);
      for (int i = 0; i < f.width * f.height; ++i) {
        depth.ptr<uint16_t>()[i] = static_cast<uint16_t>(std::clamp(std::lround(f.depth[i] * 1e4), 0L, 65535L));
      }
      WritePng(out_ / "depth" / FrameName(index), depth);
    }
  }

  const SynthJobOptions& options_;
  fs::path out_;
  std::unique_ptr<AtomicFile> video_file_;
  cv::VideoWriter video_;
  std::string codec_;
  std::thread worker_;
  std::mutex mutex_;
  std::condition_variable cv_items_, cv_space_;
  std::deque<std::pair<int, SynthFrame>> queue_;
  bool done_ = false;
  std::exception_ptr error_;
};

// Removes frame files NNNNN.png with index >= num_frames left by an earlier, longer run, so the
// folder always describes one run.
void RemoveStaleFrames(const fs::path& out, int num_frames) {
  for (const char* sub : {"images", "masks", "depth", "coverage"}) {
    const fs::path dir = out / sub;
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      if (name.size() != 9 || name.substr(5) != ".png") continue;
      if (!std::all_of(name.begin(), name.begin() + 5, [](char c) { return c >= '0' && c <= '9'; })) continue;
      if (std::stoi(name.substr(0, 5)) >= num_frames) fs::remove(entry.path());
    }
  }
}

}  // namespace

bool SynthJobOptions::IsValid(std::string* error) const {
  if (!plant.IsValid(error) || !trajectory.IsValid(error) || !render.IsValid(error) || !regions.IsValid(error)) {
    return false;
  }
  if (region_camera_stride < 1) {
    if (error) *error = fmt::format("region_camera_stride must be >= 1 (got {})", region_camera_stride);
    return false;
  }
  return true;
}

bool SynthBatchOptions::IsValid(std::string* error) const {
  if (!job.IsValid(error)) return false;
  if (count < 1 || count > 100000) {
    if (error) *error = fmt::format("count must be in [1, 100000] (got {})", count);
    return false;
  }
  if (species != "mixed" && !synth::SpeciesFromName(species)) {
    if (error) *error = fmt::format("species must be rosette, strap-leaf, compound-leaf or mixed (got {})", species);
    return false;
  }
  if (!(calibration_fraction >= 0 && calibration_fraction <= 1)) {
    if (error) *error = fmt::format("calibration_fraction must be in [0, 1] (got {})", calibration_fraction);
    return false;
  }
  return true;
}

Json SynthJobOptionsToJson(const SynthJobOptions& o) {
  Json j;
  j["plant"] = {{"species", synth::SpeciesName(o.plant.species)}, {"seed", o.plant.seed},
                {"size_scale", o.plant.size_scale}, {"fruits", o.plant.fruits}, {"flowers", o.plant.flowers},
                {"leaf_length_segments", o.plant.leaf_length_segments},
                {"leaf_width_segments", o.plant.leaf_width_segments}, {"tube_sides", o.plant.tube_sides},
                {"texture_size", o.plant.texture_size}};
  const auto& t = o.trajectory;
  j["trajectory"] = {{"num_frames", t.num_frames}, {"fps", t.fps}, {"turns", t.turns},
                     {"elevation_deg", t.elevation_deg}, {"elevation_wobble_deg", t.elevation_wobble_deg},
                     {"radius_wobble", t.radius_wobble}, {"jitter_position", t.jitter_position},
                     {"jitter_rotation_deg", t.jitter_rotation_deg}, {"speed_variation", t.speed_variation},
                     {"pauses", t.pauses}, {"pause_fraction", t.pause_fraction},
                     {"horizontal_fov_deg", t.horizontal_fov_deg}, {"width", t.width}, {"height", t.height},
                     {"fill", t.fill}, {"seed", t.seed}};
  const auto& r = o.render;
  j["render"] = {{"background", {r.raster.background.x(), r.raster.background.y(), r.raster.background.z()}},
                 {"msaa_samples", r.raster.msaa_samples}, {"motion_blur_samples", r.motion_blur_samples},
                 {"shutter", r.shutter}, {"exposure_variation", r.exposure_variation},
                 {"noise_std", r.noise_std}, {"shot_noise", r.shot_noise}, {"seed", r.seed}};
  j["regions"] = {{"edge_distance_m", o.regions.edge_distance_m}, {"min_views", o.regions.min_views},
                  {"camera_stride", o.region_camera_stride}};
  j["backend"] = BackendName(o.backend);
  return j;
}

Json SynthSummary::ToJson() const {
  Json j;
  j["output"] = output.string();
  j["species"] = species;
  j["seed"] = seed;
  j["frames"] = frames;
  j["width"] = width;
  j["height"] = height;
  j["num_vertices"] = num_vertices;
  j["num_faces"] = num_faces;
  j["video_codec"] = video_codec;
  j["gl_backend"] = gl_backend;
  Json regions;
  for (size_t l = 0; l < region_counts.size(); ++l) {
    regions[synth::RegionName(static_cast<synth::RegionLabel>(l))] = region_counts[l];
  }
  j["region_vertex_counts"] = regions;
  j["seconds"] = {{"generate", seconds_generate}, {"render", seconds_render}, {"write", seconds_write},
                  {"total", seconds_total}};
  j["traits"] = traits.ToJson();
  return j;
}

std::string SynthSummary::Text() const {
  return fmt::format(
      "synth: {} seed {} → {}\n  {} frames {}x{} ({} video), mesh {} vertices / {} faces\n"
      "  height {:.3f} m, leaf area {:.4f} m², {} internodes\n"
      "  {:.1f} s total ({:.1f} generate, {:.1f} render, {:.1f} write), {}\n",
      species, seed, output.string(), frames, width, height, video_codec.empty() ? "no" : video_codec,
      num_vertices, num_faces, traits.height_m, traits.leaf_area_m2, traits.internode_lengths_m.size(),
      seconds_total, seconds_generate, seconds_render, seconds_write, gl_backend);
}

SynthSummary RunSynthJob(const SynthJobOptions& input, const fs::path& output_dir, Context* context,
                         ProgressCallback progress) {
  const auto start = Clock::now();
  SynthJobOptions options = input;
  options.trajectory.seed = DeriveSeed(options.plant.seed, 1);
  options.render.seed = DeriveSeed(options.plant.seed, 2);
  std::string error;
  if (!options.IsValid(&error)) throw UserError("synth options", error);
  std::error_code ec;
  fs::create_directories(output_dir, ec);
  if (!fs::is_directory(output_dir)) {
    throw UserError(output_dir.string(), "cannot create the output folder", ec.message(), "a writable folder");
  }
  std::unique_ptr<Context> own_context;
  if (!context) {
    ContextOptions co;
    co.backend = options.backend;
    own_context = CreateContext(co);
    context = own_context.get();
  }

  SynthSummary summary;
  summary.output = output_dir;
  summary.gl_backend = fmt::format("{} ({})", BackendName(context->backend()), context->Description());

  // Plant, cameras, regions.
  synth::SynthPlant plant = synth::GeneratePlant(options.plant);
  const auto box = plant.mesh.BoundingBox();
  const synth::HandheldTrajectory trajectory(options.trajectory, box.center().cast<double>(),
                                             0.5 * box.diagonal().norm());
  const std::vector<Rigid3> cams_from_world = trajectory.AllCamFromWorld();
  std::vector<Rigid3> region_cams;
  for (size_t i = 0; i < cams_from_world.size(); i += options.region_camera_stride) region_cams.push_back(cams_from_world[i]);
  const synth::RegionLabels regions =
      synth::ComputeRegionLabels(plant.mesh, trajectory.camera(), region_cams, options.regions);
  summary.region_counts = regions.counts;
  summary.seconds_generate = Seconds(start);

  // Frames.
  RemoveStaleFrames(output_dir, trajectory.num_frames());
  const auto render_start = Clock::now();
  double render_seconds = 0;
  {
    SynthRenderer renderer(context, plant, trajectory, options.render);
    FrameWriter writer(options, output_dir, trajectory.camera().width, trajectory.camera().height,
                       options.trajectory.fps);
    ProgressReporter reporter("synth frames", trajectory.num_frames(), "frames", progress);
    const bool aux = options.write_masks || options.write_depth;
    for (int i = 0; i < trajectory.num_frames(); ++i) {
      const auto t = Clock::now();
      SynthFrame frame = renderer.RenderFrame(i, aux, options.write_coverage);
      render_seconds += Seconds(t);
      writer.Push(i, std::move(frame));
      reporter.Add(1);
    }
    summary.video_codec = writer.Finish();
  }
  summary.seconds_render = render_seconds;
  summary.seconds_write = Seconds(render_start) - render_seconds;

  // Cameras.
  Dataset dataset;
  dataset.cameras.push_back(trajectory.camera());
  dataset.units = "m";
  dataset.source_format = "synth";
  for (int i = 0; i < trajectory.num_frames(); ++i) {
    DatasetFrame f;
    f.name = "images/" + FrameName(i);
    f.image_path = fs::absolute(output_dir / "images" / FrameName(i));
    f.cam_from_world = cams_from_world[i];
    dataset.frames.push_back(f);
  }
  WriteTransformsJson(dataset, output_dir / "transforms.json");

  // GT mesh with labels, traits, options + summary.
  TriangleMesh& mesh = plant.mesh;
  std::vector<float> region(mesh.NumVertices()), seen(mesh.NumVertices());
  for (size_t v = 0; v < mesh.NumVertices(); ++v) {
    region[v] = static_cast<float>(static_cast<int>(regions.labels[v]));
    seen[v] = static_cast<float>(regions.views_seen[v]);
  }
  mesh.vertex_scalars["region"] = std::move(region);
  mesh.vertex_scalars["views_seen"] = std::move(seen);
  PlyWriteOptions ply;
  ply.write_uvs = false;
  ply.comments = {"UA-PlantNeRF synth GT mesh; units metres; world z up; plant base at the origin",
                  "face label: 1 leaf, 2 stem, 3 fruit/flower",
                  "vertex region: 1 leaf_surface, 2 leaf_edge, 3 stem, 4 fruit_flower, 5 occluded"};
  WritePly(output_dir / "gt_mesh.ply", mesh, ply);
  WriteJsonFile(output_dir / "traits.json", plant.traits.ToJson());

  summary.species = plant.traits.species;
  summary.seed = options.plant.seed;
  summary.frames = trajectory.num_frames();
  summary.width = trajectory.camera().width;
  summary.height = trajectory.camera().height;
  summary.num_vertices = mesh.NumVertices();
  summary.num_faces = mesh.NumFaces();
  summary.traits = plant.traits;
  summary.seconds_total = Seconds(start);
  Json record;
  record["options"] = SynthJobOptionsToJson(options);
  record["summary"] = summary.ToJson();
  WriteJsonFile(output_dir / "synth.json", record);
  return summary;
}

std::vector<SynthSummary> RunSynthBatch(const SynthBatchOptions& options, const fs::path& output_dir,
                                        ProgressCallback progress) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("synth-batch options", error);
  ContextOptions co;
  co.backend = options.job.backend;
  auto context = CreateContext(co);
  const std::vector<synth::Species> all = synth::AllSpecies();
  const int n_cal = static_cast<int>(std::lround(options.calibration_fraction * options.count));
  std::vector<SynthSummary> summaries;
  Json plants = Json::array();
  for (int i = 0; i < options.count; ++i) {
    SynthJobOptions job = options.job;
    job.plant.species = options.species == "mixed" ? all[i % all.size()] : *synth::SpeciesFromName(options.species);
    job.plant.seed = DeriveSeed(options.seed, static_cast<uint64_t>(i));
    const std::string name = fmt::format("plant_{:03d}", i);
    LogInfo("synth-batch: {} ({}/{}) {}", name, i + 1, options.count, synth::SpeciesName(job.plant.species));
    summaries.push_back(RunSynthJob(job, output_dir / name, context.get(), progress));
    plants.push_back({{"name", name}, {"path", name}, {"species", synth::SpeciesName(job.plant.species)},
                      {"seed", job.plant.seed}, {"role", ""}});
  }
  // Roles: groups of one plant per species (plants 0-2, 3-5, …) in the order even groups, then
  // odd groups; the first n_cal plants in that order are calibration plants, so both roles get
  // every species.
  std::vector<int> order;
  for (int parity = 0; parity < 2; ++parity) {
    for (int i = 0; i < options.count; ++i) {
      if ((i / static_cast<int>(all.size())) % 2 == parity) order.push_back(i);
    }
  }
  for (int k = 0; k < options.count; ++k) plants[order[k]]["role"] = k < n_cal ? "calibration" : "test";
  Json manifest;
  manifest["plants"] = plants;
  manifest["species"] = options.species;
  manifest["seed"] = options.seed;
  manifest["options"] = SynthJobOptionsToJson(options.job);
  manifest["note"] = "role: calibration plants feed conformal calibration; test plants are only evaluated";
  WriteJsonFile(output_dir / "manifest.json", manifest);
  return summaries;
}

}  // namespace plantnerf::render
