// COLMAP sparse models (cameras, images, points3D) in the text and binary formats of COLMAP 3.8,
// held exactly as COLMAP stores them (ids, raw quaternions, 2D observations, tracks) so that
// read → write → read is lossless, plus conversion to and from our Dataset.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/io/dataset.h"

namespace plantnerf {

// A camera as COLMAP stores it: the model name ("OPENCV", "SIMPLE_RADIAL", …) and its params.
struct ColmapCamera {
  uint32_t camera_id = 0;
  std::string model;            // COLMAP model name
  uint64_t width = 0, height = 0;
  std::vector<double> params;   // in COLMAP's order for `model`
  bool operator==(const ColmapCamera&) const = default;
};

// A 2D observation of an image.
struct ColmapPoint2D {
  double x = 0, y = 0;          // pixel coordinates (COLMAP convention: corner at 0,0)
  int64_t point3D_id = -1;      // -1 = not triangulated
  bool operator==(const ColmapPoint2D&) const = default;
};

// A registered image: cam_from_world as COLMAP's qvec (w x y z) and tvec.
struct ColmapImage {
  uint32_t image_id = 0;
  Eigen::Vector4d qvec = Eigen::Vector4d(1, 0, 0, 0);  // w, x, y, z (as stored; not renormalised)
  Eigen::Vector3d tvec = Eigen::Vector3d::Zero();
  uint32_t camera_id = 0;
  std::string name;             // image file name relative to the image folder
  std::vector<ColmapPoint2D> points2D;
  // The pose as a Rigid3 (quaternion normalised).
  Rigid3 cam_from_world() const;
  bool operator==(const ColmapImage&) const = default;
};

struct ColmapTrackElement {
  uint32_t image_id = 0;
  uint32_t point2D_idx = 0;
  bool operator==(const ColmapTrackElement&) const = default;
};

struct ColmapPoint3D {
  uint64_t point3D_id = 0;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  Eigen::Matrix<uint8_t, 3, 1> rgb = Eigen::Matrix<uint8_t, 3, 1>::Zero();
  double error = -1;
  std::vector<ColmapTrackElement> track;
  bool operator==(const ColmapPoint3D&) const = default;
};

struct ColmapModel {
  std::map<uint32_t, ColmapCamera> cameras;   // by camera_id
  std::map<uint32_t, ColmapImage> images;     // by image_id
  std::map<uint64_t, ColmapPoint3D> points3D; // by point3D_id
  bool operator==(const ColmapModel&) const = default;
};

// Number of parameters of a COLMAP camera model by name, or -1 when unknown. Knows all COLMAP 3.8
// models (SIMPLE_PINHOLE … THIN_PRISM_FISHEYE).
int ColmapNumParams(const std::string& model);
// COLMAP 3.8 model id ↔ name ("" / -1 when unknown).
std::string ColmapModelNameFromId(int model_id);
int ColmapModelIdFromName(const std::string& model);

// True when `dir` has cameras/images/points3D as .bin (or .txt).
bool IsColmapModelDir(const std::filesystem::path& dir);

// Reads a model folder. Prefers .bin when all three binary files exist, else .txt.
// Throws UserError naming the file and the line or record for malformed or truncated input,
// unknown camera models, wrong parameter counts, or images referring to unknown cameras.
ColmapModel ReadColmapModel(const std::filesystem::path& dir);
ColmapModel ReadColmapModelText(const std::filesystem::path& dir);
ColmapModel ReadColmapModelBinary(const std::filesystem::path& dir);

// Writes cameras/images/points3D (.txt or .bin) into `dir` (created), each file atomically.
// Text numbers are written in shortest round-trip form, so reading them back is exact.
void WriteColmapModelText(const ColmapModel& model, const std::filesystem::path& dir);
void WriteColmapModelBinary(const ColmapModel& model, const std::filesystem::path& dir);

// Maps a COLMAP camera onto our models where exact: SIMPLE_PINHOLE, PINHOLE → kPinhole;
// SIMPLE_RADIAL (k → k1), RADIAL (k1, k2), OPENCV, FULL_OPENCV with k3..k6 = 0 → kOpenCV.
// Anything else throws UserError(`where`, "unsupported COLMAP camera model …").
Camera CameraFromColmap(const ColmapCamera& camera, const std::string& where);
// PINHOLE or OPENCV (the exact inverse for our two models).
ColmapCamera ColmapFromCamera(const Camera& camera, uint32_t camera_id);

// Converts a model into a Dataset: frames sorted by image name, image paths image_dir / name,
// points_in_world from points3D. Does not check or compute bounds (LoadDataset does).
Dataset DatasetFromColmap(const ColmapModel& model, const std::filesystem::path& image_dir,
                          const std::string& where);
// Converts a Dataset into a model: camera ids 1.., image ids 1.. in frame order, names = image
// paths relative to `image_dir` (or frame names when image_dir is empty), points3D from
// points_in_world (grey, error -1, empty tracks).
ColmapModel ColmapFromDataset(const Dataset& dataset, const std::filesystem::path& image_dir = {});

}  // namespace plantnerf
