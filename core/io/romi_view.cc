#include "core/io/romi_view.h"

#include <fmt/format.h>

#include <cmath>

#include "core/io/colmap_model.h"
#include "core/io/json_values.h"
#include "core/util/check.h"

namespace plantnerf {
namespace fs = std::filesystem;

namespace {

constexpr double kTwoPi = 2.0 * M_PI;
// Slack on the radian ranges, for angles written as 6.2832 or π/2 rounded up.
constexpr double kAngleSlack = 1e-3;

const Json* Find(const Json& j, const char* key) {
  return j.contains(key) ? &j.at(key) : nullptr;
}

}  // namespace

std::string RomiLayoutName(RomiLayout layout) {
  return layout == RomiLayout::kPlantDb ? "plantdb" : "plant-imager-2019";
}

std::string RomiLayoutDescription(RomiLayout layout) {
  if (layout == RomiLayout::kPlantDb) {
    return "ROMI plantdb (2021 on): metadata/images/<id>_<channel>.json, scanner pose "
           "[x, y, z, pan, tilt] with angles in degrees";
  }
  return "ROMI plant-imager 2019-2020: metadata/images/<id>.json, no channel, pose "
         "[x, y, z, pan, tilt] with angles in radians";
}

RomiViewHeader ReadRomiViewHeader(const Json& j, const fs::path& path) {
  const std::string where = path.string();
  if (!j.is_object()) throw UserError(where, "top level is not a JSON object", DescribeJson(j));
  RomiViewHeader h;
  h.id = path.stem().string();
  const Json* channel = Find(j, "channel");
  const Json* pose = Find(j, "pose");
  const Json* approximate = Find(j, "approximate_pose");
  if (channel != nullptr) {
    if (!channel->is_string() || channel->get<std::string>().empty()) {
      throw UserError(where + ": channel", "is not a channel name", DescribeJson(*channel),
                      "a string such as \"rgb\"");
    }
    h.layout = RomiLayout::kPlantDb;
    h.channel = channel->get<std::string>();
  } else if (pose != nullptr && approximate == nullptr) {
    h.layout = RomiLayout::kImager2019;
    h.channel = "rgb";
  } else {
    h.layout = RomiLayout::kPlantDb;
    const auto us = h.id.rfind('_');
    if (us == std::string::npos || us + 1 == h.id.size()) {
      throw UserError(where, "cannot tell which ROMI layout this metadata file follows", "",
                      "a \"channel\" key (plantdb layout, <id>_<channel>.json) or a \"pose\" "
                      "[x, y, z, pan, tilt] in radians (plant-imager 2019-2020 layout)");
    }
    h.channel = h.id.substr(us + 1);
  }

  // The scanner pose: "pose" (exact) before "approximate_pose".
  const char* pose_key = pose != nullptr ? "pose" : "approximate_pose";
  const Json* p = pose != nullptr ? pose : approximate;
  if (p == nullptr) return h;
  const std::string pctx = where + ": " + pose_key;
  if (!p->is_array() || p->size() != 5) {
    throw UserError(pctx, "is not [x, y, z, pan, tilt]", DescribeJson(*p), "an array of 5 numbers");
  }
  double v[5];
  for (int k = 0; k < 5; ++k) v[k] = JsonFiniteNumber((*p)[k], fmt::format("{}[{}]", pctx, k));
  h.scanner_position_mm = Eigen::Vector3d(v[0], v[1], v[2]);
  if (h.layout == RomiLayout::kImager2019) {
    if (std::abs(v[3]) > kTwoPi + kAngleSlack) {
      throw UserError(pctx + "[3] (pan)", "is out of range for an angle in radians",
                      fmt::format("{}", v[3]),
                      "radians in [-2π, 2π]: the plant-imager 2019-2020 layout (no \"channel\" "
                      "key) stores angles in radians; this value looks like degrees");
    }
    if (std::abs(v[4]) > M_PI / 2 + kAngleSlack) {
      throw UserError(pctx + "[4] (tilt)", "is out of range for an angle in radians",
                      fmt::format("{}", v[4]),
                      "radians in [-π/2, π/2]: the plant-imager 2019-2020 layout (no \"channel\" "
                      "key) stores angles in radians; this value looks like degrees");
    }
    h.scanner_pan_rad = v[3];
    h.scanner_tilt_rad = v[4];
  } else {
    h.scanner_pan_rad = v[3] * M_PI / 180.0;
    h.scanner_tilt_rad = v[4] * M_PI / 180.0;
  }
  return h;
}

RomiViewCamera ReadRomiViewCamera(const Json& j, const fs::path& path, const RomiViewHeader& header) {
  const std::string where = path.string();
  RomiViewCamera out;
  if (j.contains("colmap_camera")) {
    out.block = "colmap_camera";
  } else if (header.layout == RomiLayout::kPlantDb && j.contains("camera")) {
    out.block = "camera";
  } else if (header.layout == RomiLayout::kImager2019) {
    throw UserError(where, "missing key \"colmap_camera\"", "",
                    "the plant-imager 2019-2020 layout keeps COLMAP's camera next to the pose: "
                    "colmap_camera {camera_model, rotmat, tvec}");
  } else {
    throw UserError(where, "missing key \"camera\" (or \"colmap_camera\")", "",
                    "a camera block with camera_model, rotmat and tvec");
  }
  const Json& block = j.at(out.block);
  const std::string bctx = where + ": " + out.block;
  if (!block.is_object()) throw UserError(bctx, "is not a JSON object", DescribeJson(block));
  if (!block.contains("camera_model")) {
    throw UserError(bctx, "missing key \"camera_model\"", "", "{model, width, height, params}");
  }
  const Json& model = block.at("camera_model");
  const std::string mctx = bctx + ".camera_model";
  if (!model.is_object()) throw UserError(mctx, "is not a JSON object", DescribeJson(model));
  ColmapCamera cc;
  cc.model = JsonGet<std::string>(model, "model", mctx, "a COLMAP model name such as \"OPENCV\"");
  for (const char* key : {"width", "height"}) {
    if (!model.contains(key)) {
      throw UserError(mctx, fmt::format("missing key \"{}\"", key), "", "a positive integer");
    }
  }
  cc.width = static_cast<uint64_t>(JsonPositiveInt(model.at("width"), mctx + ".width"));
  cc.height = static_cast<uint64_t>(JsonPositiveInt(model.at("height"), mctx + ".height"));
  if (!model.contains("params") || !model.at("params").is_array()) {
    throw UserError(mctx, "missing key \"params\"", "", "an array of camera parameters");
  }
  for (size_t k = 0; k < model.at("params").size(); ++k) {
    cc.params.push_back(
        JsonFiniteNumber(model.at("params")[k], fmt::format("{}.params[{}]", mctx, k)));
  }
  out.camera = CameraFromColmap(cc, mctx);
  if (!block.contains("rotmat")) throw UserError(bctx, "missing key \"rotmat\"", "", "a 3x3 rotation");
  if (!block.contains("tvec")) throw UserError(bctx, "missing key \"tvec\"", "", "3 numbers");
  const Eigen::Matrix3d r = JsonMatrix(block.at("rotmat"), 3, 3, bctx + ".rotmat");
  std::string why;
  if (!IsRotationMatrix(r, 1e-3, &why)) throw UserError(bctx + ".rotmat", why);
  const Json& tv = block.at("tvec");
  if (!tv.is_array() || tv.size() != 3) {
    throw UserError(bctx + ".tvec", "is not 3 numbers", DescribeJson(tv), "an array of 3 numbers");
  }
  Eigen::Vector3d t;
  for (int k = 0; k < 3; ++k) t[k] = JsonFiniteNumber(tv[k], fmt::format("{}.tvec[{}]", bctx, k));
  Matrix3x4d m;
  m << r, t;
  out.cam_from_world = Rigid3::FromMatrix(m);
  return out;
}

}  // namespace plantnerf
