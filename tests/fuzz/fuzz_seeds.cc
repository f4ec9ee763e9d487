// fuzz_seeds: writes the seed corpus of every fuzz target (tests/fuzz/corpus/<target>/) from the
// project's own writers and the built-in tiny-orbit sample, so every seed is a valid file of the
// current format and licence-clean (nothing comes from third-party data):
//
//   fuzz_seeds tests/fuzz/corpus
//
// scripts/fuzz adds seeds from ../shared/data at run time (never committed).
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

#include "core/conformal/calibration_store.h"
#include "core/conformal/residual_file.h"
#include "core/field/field.h"
#include "core/io/colmap_model.h"
#include "core/io/dataset.h"
#include "core/io/gltf_io.h"
#include "core/io/mesh_io.h"
#include "core/io/transforms_json.h"
#include "core/pipeline/record_file.h"
#include "core/pipeline/stage_runner.h"
#include "core/pipeline/train_stage.h"
#include "core/model/checkpoint.h"
#include "core/util/json.h"
#include "tests/fuzz/fuzz_support.h"

namespace fs = std::filesystem;
using namespace plantnerf;
using fuzz::Section;

namespace {

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Writes one seed file and says so.
void Seed(const fs::path& out, const std::string& target, const std::string& name,
          const std::string& bytes) {
  const fs::path path = out / target / name;
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
  std::cout << path.string() << " (" << bytes.size() << " bytes)\n";
}

// The files of `dir` as sections named relative to it.
std::vector<Section> SectionsOf(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  std::vector<Section> sections;
  for (const auto& f : files) sections.push_back({fs::relative(f, dir).generic_string(), ReadAll(f)});
  return sections;
}

// A small labelled, coloured mesh with a vertex scalar (a tetrahedron).
TriangleMesh Tetrahedron() {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  m.vertex_colors = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  m.vertex_normals = {{-1, -1, -1}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (auto& n : m.vertex_normals) n.normalize();
  m.face_labels = {0, 1, 2, 1};
  m.vertex_scalars["u_ep"] = {0.1f, 0.2f, 0.3f, 0.4f};
  return m;
}

// A tiny but complete checkpoint: a 2-level hash grid with 8-neuron MLPs.
model::Checkpoint TinyCheckpoint() {
  const Json field = {
      {"otype", "HashGridField"},
      {"encoding", {{"n_levels", 2}, {"n_features_per_level", 2}, {"log2_hashmap_size", 10},
                    {"base_resolution", 4}, {"max_resolution", 8}}},
      {"trunk", {{"n_neurons", 8}, {"n_hidden_layers", 1}, {"n_geo_features", 4}}},
      {"color_mlp", {{"n_neurons", 8}, {"n_hidden_layers", 1}}}};
  std::unique_ptr<Field> f = MakeField(field);
  model::Checkpoint c;
  c.config = {{"name", "tiny"},
              {"field", f->Config()},
              {"occupancy", {{"resolution", 8}}},
              {"sampling", {{"mode", "march"}}},
              {"training", {{"background", {0.0, 0.0, 0.0}}}},
              {"scene_box", {{"min_in_world", {-1.0, -1.0, -1.0}}, {"scale", 2.0}}}};
  c.step = 10;
  c.rng.state = 1;
  c.rng.inc = 3;
  for (ParameterBlock* b : f->Parameters()) {
    c.block_names.push_back(b->name);
    c.values.push_back(b->values);
  }
  OccupancyGridOptions grid_options;
  grid_options.resolution = 8;
  c.grid = OccupancyGrid(grid_options).GetState();
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_seeds <corpus dir>\n";
    return 2;
  }
  const fs::path out = argv[1];
  const fs::path tmp = fs::temp_directory_path() / ("plantnerf-fuzz-seeds-" + std::to_string(::getpid()));
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  const fs::path sample = fs::path(PLANTNERF_RESOURCE_DIR) / "samples" / "tiny-orbit" / "transforms.json";
  const std::string sample_json = ReadAll(sample);

  // transforms.json: the sample, and a per-frame-intrinsics OPENCV file written by the writer.
  LoadDatasetOptions no_images;
  no_images.check_images_exist = false;
  no_images.check_image_size = false;
  Dataset dataset = LoadDataset(sample, no_images);
  Seed(out, "transforms_json", "tiny_orbit.json", sample_json);
  {
    Dataset d = dataset;
    d.frames.resize(2);
    d.cameras.push_back(Camera::OpenCV(48, 36, 41, 39, 24.5, 17.5, 0.01, -0.002, 0.001, 0.0005));
    d.frames[1].camera_index = 1;
    WriteTransformsJson(d, tmp / "t" / "transforms.json");
    Seed(out, "transforms_json", "two_cameras_opencv.json", ReadAll(tmp / "t" / "transforms.json"));
  }

  // COLMAP text and binary: the sample's cameras and three frames, with points and tracks.
  {
    Dataset d = dataset;
    d.frames.resize(3);
    ColmapModel model = ColmapFromDataset(d);
    for (uint64_t id = 1; id <= 3; ++id) {
      ColmapPoint3D p;
      p.point3D_id = id;
      p.xyz = Eigen::Vector3d(0.1 * id, -0.2, 0.05 * id);
      p.rgb = Eigen::Matrix<uint8_t, 3, 1>(200, 100, static_cast<uint8_t>(id));
      p.error = 0.5;
      for (auto& [image_id, image] : model.images) {
        ColmapPoint2D pt;
        pt.x = 10.0 + id;
        pt.y = 12.0;
        pt.point3D_id = static_cast<int64_t>(id);
        image.points2D.push_back(pt);
        p.track.push_back({image_id, static_cast<uint32_t>(image.points2D.size() - 1)});
      }
      model.points3D[id] = p;
    }
    WriteColmapModelText(model, tmp / "ct");
    WriteColmapModelBinary(model, tmp / "cb");
    Seed(out, "colmap_text", "three_frames.txt", fuzz::JoinSections(SectionsOf(tmp / "ct")));
    Seed(out, "colmap_binary", "three_frames.bin", fuzz::JoinSections(SectionsOf(tmp / "cb")));
  }

  // ROMI: two rgb frames (camera and colmap_camera blocks), a mask channel, files.json,
  // scan.toml of a physical scanner and images.json with a bounding box.
  {
    std::vector<Section> s;
    for (int i = 0; i < 2; ++i) {
      const Rigid3& pose = dataset.frames[i].cam_from_world;
      const Eigen::Matrix3d r = pose.rotation.toRotationMatrix();
      Json rotmat = Json::array();
      for (int row = 0; row < 3; ++row) rotmat.push_back({r(row, 0), r(row, 1), r(row, 2)});
      const Json block = {
          {"camera_model",
           {{"model", "OPENCV"}, {"width", 48}, {"height", 36},
            {"params", {40.0, 40.0, 24.0, 18.0, 0.001, 0.0, 0.0, 0.0}}}},
          {"rotmat", rotmat},
          {"tvec", {pose.translation.x(), pose.translation.y(), pose.translation.z()}}};
      const std::string id = fmt::format("{:05d}", i);
      s.push_back({"metadata/images/" + id + "_rgb.json",
                   Json{{i == 0 ? "camera" : "colmap_camera", block}, {"channel", "rgb"}}.dump(1)});
      s.push_back({"metadata/images/" + id + "_leaf.json", Json{{"camera", block}}.dump()});
    }
    s.push_back({"files.json", Json{{"filesets", {{{"id", "images"},
                                                   {"files", {{{"id", "00000_rgb"}, {"file", "00000_rgb.jpg"}}}}}}}}
                                   .dump(1)});
    s.push_back({"scan.toml", "[Scan.scanner.cnc]\nmodule = \"romiscanner.grbl\"\n"});
    s.push_back({"metadata/images.json",
                 Json{{"bounding_box", {{"x", {-1, 1}}, {"y", {-1, 1}}, {"z", {0, 2}}}}}.dump(1)});
    Seed(out, "romi", "two_frames.txt", fuzz::JoinSections(s));
  }

  // Meshes.
  const TriangleMesh mesh = Tetrahedron();
  PlyWriteOptions ascii;
  ascii.binary = false;
  ascii.comments = {"units m"};
  WritePly(tmp / "a.ply", mesh, ascii);
  WritePly(tmp / "b.ply", mesh);
  Seed(out, "ply", "tetra_ascii.ply", ReadAll(tmp / "a.ply"));
  Seed(out, "ply", "tetra_binary.ply", ReadAll(tmp / "b.ply"));
  Seed(out, "obj", "two_objects.obj",
       "# two objects\nv 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nv 0 0 1 1 1 1\nvt 0 0\nvt 1 0\n"
       "vn 0 0 1\no leaf_1\nf 1/1/1 2/2/1 3\ng stem\nf -1 -2 -3 -4\n");
  WriteGlb(tmp / "m.glb", mesh);
  Seed(out, "gltf", "tetra.glb", ReadAll(tmp / "m.glb"));

  // Checkpoint (mode byte 1: the target recomputes the checksum; the file's own is valid too).
  model::WriteCheckpoint(tmp / "c.bin", TinyCheckpoint());
  Seed(out, "checkpoint", "tiny.bin", std::string(1, '\1') + ReadAll(tmp / "c.bin"));

  // Calibration store of three plants.
  {
    std::vector<conformal::PlantScores> plants = {
        {"p1", {0.1f, 0.5f, 0.2f, 1.5f}}, {"p2", {0.3f, 0.05f, 2.0f}}, {"p3", {0.7f, 0.9f}}};
    conformal::CalibrationOptions options;
    options.preset = "fast";
    options.frames_per_plant = 2;
    conformal::SaveCalibrationStore(conformal::BuildCalibrationStore(plants, options), tmp / "cal");
    Seed(out, "calibration_store", "three_plants.txt", fuzz::JoinSections(SectionsOf(tmp / "cal")));
  }

  // Residual files, version 1 (no regions) and 2.
  {
    const std::vector<float> pred = {0.1f, 0.2f, 0.3f, 0.5f, 0.5f, 0.5f, 0.9f, 0.8f, 0.7f};
    const std::vector<float> truth = {0.1f, 0.25f, 0.3f, 0.4f, 0.6f, 0.5f, 1.0f, 0.8f, 0.6f};
    const std::vector<float> u_al = {0.01f, 0.02f, 0.03f}, u_ep = {0.001f, 0.002f, 0.0f};
    const std::vector<uint8_t> regions = {0, 1, 2};
    conformal::WriteResidualFile(tmp / "r1.bin", pred, truth, u_al, u_ep, {});
    conformal::WriteResidualFile(tmp / "r2.bin", pred, truth, u_al, u_ep, regions);
    Seed(out, "residuals", "v1.bin", ReadAll(tmp / "r1.bin"));
    Seed(out, "residuals", "v2_regions.bin", ReadAll(tmp / "r2.bin"));
  }

  // project.json: every plant stage done, train interrupted with progress, as RunStages writes it.
  {
    const fs::path project = tmp / "project";
    fs::create_directories(project);
    std::ofstream(project / "input.txt") << "an input file the stages fingerprint\n";
    pipeline::RecordFile record(project / "project.json");
    record.json()["format"] = "plantnerf project 1";
    std::vector<pipeline::StageSpec> specs;
    for (const std::string& name : pipeline::PlantStageNames()) {
      pipeline::StageSpec spec;
      spec.name = name;
      spec.options = name == "train" ? pipeline::TrainStageOptions().ToJson() : Json{{"stage", name}};
      spec.inputs = {project / "input.txt"};
      spec.run = [name](const pipeline::StageContext& context) {
        if (name == "train") context.record_progress({{"step", 500}, {"active_s", 12.5}});
        pipeline::StageOutcome outcome;
        outcome.status = name == "train" ? pipeline::StageStatus::kInterrupted : pipeline::StageStatus::kDone;
        return outcome;
      };
      specs.push_back(spec);
    }
    pipeline::StageRunOptions options;
    options.print = false;
    pipeline::RunStages(&record, specs, options, pipeline::StageContext());
    Seed(out, "project_json", "train_interrupted.json", ReadAll(project / "project.json"));
  }

  // Presets: the built-in fast preset, and a child of a parent file beside it.
  Seed(out, "preset", "fast.json", ReadAll(fs::path(PLANTNERF_RESOURCE_DIR) / "presets" / "fast.json"));
  Seed(out, "preset", "parent_chain.txt",
       fuzz::JoinSections(
           {{"preset.json", R"({"parent": "base.json", "training": {"iterations": 50, "lr_decay": "cosine"}})"},
            {"base.json", R"({"parent": "fast", "sampling": {"mode": "hierarchical", "coarse_samples": 16},
  "field": {"otype": "NerfMlpField", "trunk": {"n_neurons": 32, "n_hidden_layers": 4, "skip_layers": [2]}}})"}}));

  // Batch manifest: two plants (a dataset and a folder) with overrides.
  Seed(out, "batch_manifest", "two_plants.txt",
       fuzz::JoinSections(
           {{"manifest.json", R"({"name": "b", "description": "seed",
  "defaults": {"preset": "fast", "iters": 100, "time_budget": "2m", "background": "1,1,1"},
  "plants": [{"name": "p1", "input": "p1/transforms.json", "role": "calibration", "K": 4},
             {"name": "p2", "input": "p2", "role": "test", "downscale": 2, "alpha": 0.1}]})"},
            {"p1/transforms.json", sample_json},
            {"p2/transforms.json", sample_json}}));

  fs::remove_all(tmp);
  return 0;
}
