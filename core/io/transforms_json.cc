#include "core/io/transforms_json.h"

#include <fmt/format.h>

#include <cmath>
#include <tuple>
#include <optional>

#include "core/io/image.h"
#include "core/io/json_values.h"
#include "core/util/check.h"
#include "core/util/file.h"

namespace plantnerf {
namespace fs = std::filesystem;

Eigen::Matrix4d OpenGlFromOpenCv() {
  return Eigen::Vector4d(1, -1, -1, 1).asDiagonal();
}

namespace {

// Intrinsic keys of transforms.json; a frame may override any of them.
constexpr const char* kIntrinsicKeys[] = {"fl_x", "fl_y", "cx", "cy", "w", "h", "k1", "k2", "p1",
                                          "p2", "k3", "k4", "camera_angle_x", "camera_angle_y",
                                          "camera_model", "is_fisheye"};

// The intrinsic keys in effect for a frame: the top level, overridden by the frame's own.
Json MergedIntrinsics(const Json& top, const Json& frame) {
  Json merged = Json::object();
  for (const char* key : kIntrinsicKeys) {
    if (frame.contains(key) && !frame.at(key).is_null()) {
      merged[key] = frame.at(key);
    } else if (top.contains(key) && !top.at(key).is_null()) {
      merged[key] = top.at(key);
    }
  }
  return merged;
}

std::optional<double> OptionalNumber(const Json& j, const char* key, const std::string& ctx) {
  if (!j.contains(key)) return std::nullopt;
  return JsonFiniteNumber(j.at(key), ctx + "." + key);
}

fs::path ResolveImagePath(const fs::path& json_dir, const std::string& file_path) {
  fs::path p = fs::path(file_path);
  if (p.is_relative()) p = json_dir / p;
  p = p.lexically_normal();
  std::error_code ec;
  if (!p.has_extension() && !fs::exists(p, ec)) {
    for (const char* ext : {".png", ".jpg", ".jpeg", ".PNG", ".JPG"}) {
      fs::path candidate = p;
      candidate += ext;
      if (fs::exists(candidate, ec)) return candidate;
    }
  }
  return p;
}

Camera CameraFromIntrinsics(const Json& in, const std::string& ctx, const fs::path& image_path) {
  if (in.contains("is_fisheye") && in.at("is_fisheye").is_boolean() && in.at("is_fisheye").get<bool>()) {
    throw UserError(ctx, "fisheye cameras (is_fisheye) are not supported", "", "a pinhole or OPENCV camera");
  }
  std::string model_name;
  if (in.contains("camera_model")) {
    if (!in.at("camera_model").is_string()) {
      throw UserError(ctx + ".camera_model", "is not a string", DescribeJson(in.at("camera_model")));
    }
    model_name = in.at("camera_model").get<std::string>();
    if (model_name != "OPENCV" && model_name != "PINHOLE" && model_name != "SIMPLE_PINHOLE" &&
        model_name != "SIMPLE_RADIAL" && model_name != "RADIAL") {
      throw UserError(ctx + ".camera_model", "unsupported camera model", "\"" + model_name + "\"",
                      "OPENCV, PINHOLE, SIMPLE_PINHOLE, SIMPLE_RADIAL or RADIAL");
    }
  }
  int w = 0, h = 0;
  if (in.contains("w") || in.contains("h")) {
    if (!in.contains("w")) throw UserError(ctx, "missing key \"w\"", "", "the image width (with \"h\")");
    if (!in.contains("h")) throw UserError(ctx, "missing key \"h\"", "", "the image height (with \"w\")");
    w = JsonPositiveInt(in.at("w"), ctx + ".w");
    h = JsonPositiveInt(in.at("h"), ctx + ".h");
  } else {
    // NeRF-synthetic style files give no size: take it from the image.
    try {
      const ImageSize size = ReadImageSize(image_path);
      w = size.width;
      h = size.height;
    } catch (const UserError& e) {
      throw UserError(ctx, "missing keys \"w\"/\"h\" and the image size cannot be read", e.what());
    }
  }
  double fx, fy;
  if (auto v = OptionalNumber(in, "fl_x", ctx)) {
    fx = *v;
  } else if (auto a = OptionalNumber(in, "camera_angle_x", ctx)) {
    if (!(*a > 0 && *a < M_PI)) {
      throw UserError(ctx + ".camera_angle_x", "must be in (0, pi) radians", fmt::format("{}", *a));
    }
    fx = 0.5 * w / std::tan(0.5 * *a);
  } else {
    throw UserError(ctx, "missing key \"fl_x\"", "", "a focal length (fl_x or camera_angle_x)");
  }
  if (auto v = OptionalNumber(in, "fl_y", ctx)) {
    fy = *v;
  } else if (auto a = OptionalNumber(in, "camera_angle_y", ctx); a && !in.contains("fl_x")) {
    if (!(*a > 0 && *a < M_PI)) {
      throw UserError(ctx + ".camera_angle_y", "must be in (0, pi) radians", fmt::format("{}", *a));
    }
    fy = 0.5 * h / std::tan(0.5 * *a);
  } else {
    fy = fx;
  }
  const double cx = OptionalNumber(in, "cx", ctx).value_or(0.5 * w);
  const double cy = OptionalNumber(in, "cy", ctx).value_or(0.5 * h);
  // A principal point far outside the image (cx = 1e308) is a broken file, not a camera.
  for (const auto& [key, c, size] : {std::tuple{"cx", cx, w}, std::tuple{"cy", cy, h}}) {
    if (!(c >= -size && c <= 2.0 * size)) {
      throw UserError(ctx + "." + key, "principal point is far outside the image",
                      fmt::format("{}", c), fmt::format("a value in [{}, {}] (image size {})",
                                                        -size, 2 * size, size));
    }
  }
  const bool has_distortion_keys =
      in.contains("k1") || in.contains("k2") || in.contains("p1") || in.contains("p2");
  for (const char* key : {"k3", "k4"}) {
    if (auto v = OptionalNumber(in, key, ctx); v && *v != 0) {
      throw UserError(ctx + "." + key, "is not supported (only k1 k2 p1 p2 distortion)",
                      fmt::format("{}", *v), "0 or absent");
    }
  }
  Camera cam;
  if (has_distortion_keys || model_name == "OPENCV" || model_name == "SIMPLE_RADIAL" ||
      model_name == "RADIAL") {
    cam = Camera::OpenCV(w, h, fx, fy, cx, cy, OptionalNumber(in, "k1", ctx).value_or(0),
                         OptionalNumber(in, "k2", ctx).value_or(0),
                         OptionalNumber(in, "p1", ctx).value_or(0),
                         OptionalNumber(in, "p2", ctx).value_or(0));
  } else {
    cam = Camera::Pinhole(w, h, fx, fy, cx, cy);
  }
  std::string error;
  if (!cam.IsValid(&error)) throw UserError(ctx, "invalid camera: " + error);
  return cam;
}

int AddCamera(Dataset* dataset, const Camera& camera) {
  for (size_t i = 0; i < dataset->cameras.size(); ++i) {
    if (dataset->cameras[i] == camera) return static_cast<int>(i);
  }
  dataset->cameras.push_back(camera);
  return static_cast<int>(dataset->cameras.size() - 1);
}

}  // namespace

Dataset ReadTransformsJson(const fs::path& file) {
  RequireFile(file, "transforms.json");
  const std::string where = file.string();
  const Json j = ReadJsonFileLenient(file);
  if (!j.is_object()) throw UserError(where, "top level is not a JSON object", DescribeJson(j), "an object");
  if (!j.contains("frames")) throw UserError(where, "missing key \"frames\"", "", "an array of frames");
  const Json& frames = j.at("frames");
  if (!frames.is_array()) throw UserError(where, "key \"frames\" is not an array", DescribeJson(frames));
  if (frames.empty()) throw UserError(where, "\"frames\" is empty", "", "at least one frame");

  const fs::path json_dir = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  Dataset dataset;
  dataset.source_format = "transforms.json";
  dataset.convention = "world_from_cam, OpenGL camera axes (x right, y up, looking along -z)";
  dataset.units = "unknown";
  if (j.contains("units")) {
    const std::string units = JsonGet<std::string>(j, "units", where, "\"mm\", \"m\" or \"unknown\"");
    if (units != "mm" && units != "m" && units != "unknown") {
      throw UserError(where + ": units", "unknown units", "\"" + units + "\"", "\"mm\", \"m\" or \"unknown\"");
    }
    dataset.units = units;
  }
  if (j.contains("aabb_scale")) {
    dataset.aabb_scale = JsonFiniteNumber(j.at("aabb_scale"), where + ": aabb_scale");
    if (!(dataset.aabb_scale > 0)) {
      throw UserError(where + ": aabb_scale", "must be > 0", fmt::format("{}", dataset.aabb_scale),
                      "a positive scale (instant-ngp: 1, 2, 4, ... 128)");
    }
  }
  if (j.contains("scene_bounds")) {
    // plantnerf extension: the bounds of the dataset this file was written from (e.g. from SfM
    // points, which transforms.json cannot carry).
    const std::string bctx = where + ": scene_bounds";
    const Json& b = j.at("scene_bounds");
    if (!b.is_object() || !b.contains("min") || !b.contains("max")) {
      throw UserError(bctx, "is not {\"min\": [x, y, z], \"max\": [x, y, z]}", DescribeJson(b));
    }
    const Eigen::MatrixXd lo = JsonMatrix(Json::array({b.at("min")}), 1, 3, bctx + ".min");
    const Eigen::MatrixXd hi = JsonMatrix(Json::array({b.at("max")}), 1, 3, bctx + ".max");
    dataset.bounds = AlignedBox(lo.row(0).transpose(), hi.row(0).transpose());
    if (dataset.bounds.IsEmpty()) throw UserError(bctx, "min is larger than max");
  }
  for (size_t i = 0; i < frames.size(); ++i) {
    const Json& f = frames[i];
    const std::string ctx = fmt::format("{}: frames[{}]", where, i);
    if (!f.is_object()) throw UserError(ctx, "is not a JSON object", DescribeJson(f), "an object");
    const std::string file_path = JsonGet<std::string>(f, "file_path", ctx, "the image path (a string)");
    if (file_path.empty()) throw UserError(ctx + ".file_path", "is empty", "", "an image path");
    if (file_path.find('\0') != std::string::npos) {
      throw UserError(ctx + ".file_path", "contains a NUL byte", "", "an image path");
    }
    if (!f.contains("transform_matrix")) {
      throw UserError(ctx, "missing key \"transform_matrix\"", "", "a 4x4 world_from_cam matrix");
    }
    const std::string mctx = ctx + ".transform_matrix";
    const Eigen::Matrix4d world_from_cam_gl = JsonMatrix(f.at("transform_matrix"), 4, 4, mctx, 3);
    if ((world_from_cam_gl.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-6) {
      throw UserError(mctx, "last row is not [0, 0, 0, 1]",
                      fmt::format("[{}]", fmt::join(world_from_cam_gl.row(3).data(),
                                                    world_from_cam_gl.row(3).data() + 4, ", ")));
    }
    std::string why;
    if (!IsRotationMatrix(world_from_cam_gl.topLeftCorner<3, 3>(), 1e-3, &why)) {
      throw UserError(mctx, why, "", "a rigid transform (orthonormal rotation, det +1, no scale)");
    }
    const Eigen::Matrix4d world_from_cam_cv = world_from_cam_gl * OpenGlFromOpenCv();
    DatasetFrame frame;
    frame.name = fs::path(file_path).lexically_normal().generic_string();
    frame.image_path = ResolveImagePath(json_dir, file_path);
    frame.cam_from_world = Rigid3::FromMatrix4(world_from_cam_cv).Inverse();
    // nerfstudio's optional per-frame plant mask (relative to the json's folder; 0 = not plant).
    if (f.contains("mask_path") && !f.at("mask_path").is_null()) {
      const std::string mask_path =
          JsonGet<std::string>(f, "mask_path", ctx, "the mask image path (a string)");
      if (mask_path.empty() || mask_path.find('\0') != std::string::npos) {
        throw UserError(ctx + ".mask_path", "is empty or contains a NUL byte", "", "a mask image path");
      }
      frame.mask_path = ResolveImagePath(json_dir, mask_path);
    }
    frame.camera_index = AddCamera(&dataset, CameraFromIntrinsics(MergedIntrinsics(j, f), ctx, frame.image_path));
    dataset.frames.push_back(std::move(frame));
  }
  return dataset;
}

namespace {
void PutIntrinsics(const Camera& cam, Json* j) {
  (*j)["camera_model"] = std::string(CameraModelName(cam.model));
  (*j)["w"] = cam.width;
  (*j)["h"] = cam.height;
  (*j)["fl_x"] = cam.fx;
  (*j)["fl_y"] = cam.fy;
  (*j)["cx"] = cam.cx;
  (*j)["cy"] = cam.cy;
  (*j)["camera_angle_x"] = 2.0 * std::atan(0.5 * cam.width / cam.fx);
  (*j)["camera_angle_y"] = 2.0 * std::atan(0.5 * cam.height / cam.fy);
  if (cam.model == CameraModel::kOpenCV) {
    (*j)["k1"] = cam.k1;
    (*j)["k2"] = cam.k2;
    (*j)["p1"] = cam.p1;
    (*j)["p2"] = cam.p2;
  }
}
}  // namespace

Json TransformsJsonFromDataset(const Dataset& dataset, const fs::path& json_dir) {
  THROW_CHECK(!dataset.cameras.empty());
  Json j = Json::object();
  const bool shared = dataset.cameras.size() == 1;
  if (shared) PutIntrinsics(dataset.cameras[0], &j);
  if (dataset.aabb_scale != 0) j["aabb_scale"] = dataset.aabb_scale;
  if (!dataset.units.empty() && dataset.units != "unknown") j["units"] = dataset.units;
  if (!dataset.bounds.IsEmpty()) {
    const AlignedBox& b = dataset.bounds;
    j["scene_bounds"] = {{"min", {b.min.x(), b.min.y(), b.min.z()}},
                         {"max", {b.max.x(), b.max.y(), b.max.z()}}};
  }
  Json frames = Json::array();
  for (const DatasetFrame& f : dataset.frames) {
    Json jf = Json::object();
    std::string file_path = f.name;
    if (!f.image_path.empty()) {
      const fs::path rel = fs::absolute(f.image_path).lexically_normal().lexically_relative(
          fs::absolute(json_dir).lexically_normal());
      file_path = rel.empty() ? fs::path(f.image_path).generic_string() : rel.generic_string();
    }
    jf["file_path"] = file_path;
    if (!f.mask_path.empty() && !f.mask_marks_background) {
      const fs::path rel = fs::absolute(f.mask_path).lexically_normal().lexically_relative(
          fs::absolute(json_dir).lexically_normal());
      jf["mask_path"] = rel.empty() ? f.mask_path.generic_string() : rel.generic_string();
    }
    const Eigen::Matrix4d world_from_cam_gl = f.cam_from_world.Inverse().ToMatrix4() * OpenGlFromOpenCv();
    Json m = Json::array();
    for (int r = 0; r < 4; ++r) {
      Json row = Json::array();
      for (int c = 0; c < 4; ++c) row.push_back(world_from_cam_gl(r, c));
      m.push_back(row);
    }
    jf["transform_matrix"] = m;
    if (!shared) PutIntrinsics(dataset.cameras.at(f.camera_index), &jf);
    frames.push_back(jf);
  }
  j["frames"] = frames;
  return j;
}

void WriteTransformsJson(const Dataset& dataset, const fs::path& file) {
  const fs::path dir = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  WriteJsonFile(file, TransformsJsonFromDataset(dataset, dir));
}

}  // namespace plantnerf
