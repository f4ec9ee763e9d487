#include "core/io/colmap_model.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <type_traits>

#include "core/util/check.h"
#include "core/util/file.h"

namespace plantnerf {
namespace fs = std::filesystem;

namespace {

struct ModelInfo {
  int id;
  const char* name;
  int num_params;
};
constexpr ModelInfo kModels[] = {
    {0, "SIMPLE_PINHOLE", 3}, {1, "PINHOLE", 4},       {2, "SIMPLE_RADIAL", 4},
    {3, "RADIAL", 5},         {4, "OPENCV", 8},        {5, "OPENCV_FISHEYE", 8},
    {6, "FULL_OPENCV", 12},   {7, "FOV", 5},           {8, "SIMPLE_RADIAL_FISHEYE", 4},
    {9, "RADIAL_FISHEYE", 5}, {10, "THIN_PRISM_FISHEYE", 12},
};

constexpr uint64_t kInvalidPoint3DId = std::numeric_limits<uint64_t>::max();

}  // namespace

int ColmapNumParams(const std::string& model) {
  for (const auto& m : kModels) {
    if (model == m.name) return m.num_params;
  }
  return -1;
}

std::string ColmapModelNameFromId(int model_id) {
  for (const auto& m : kModels) {
    if (model_id == m.id) return m.name;
  }
  return "";
}

int ColmapModelIdFromName(const std::string& model) {
  for (const auto& m : kModels) {
    if (model == m.name) return m.id;
  }
  return -1;
}

Rigid3 ColmapImage::cam_from_world() const {
  return Rigid3(Eigen::Quaterniond(qvec(0), qvec(1), qvec(2), qvec(3)), tvec);
}

bool IsColmapModelDir(const fs::path& dir) {
  std::error_code ec;
  for (const char* ext : {".bin", ".txt"}) {
    if (fs::is_regular_file(dir / (std::string("cameras") + ext), ec) &&
        fs::is_regular_file(dir / (std::string("images") + ext), ec)) {
      return true;
    }
  }
  return false;
}

// ------------------------------------------------------------------------------------------------
// Shared validation.

namespace {

void CheckCamera(const ColmapCamera& camera, const std::string& where) {
  const int n = ColmapNumParams(camera.model);
  if (n < 0) {
    throw UserError(where, "unknown COLMAP camera model", "\"" + camera.model + "\"",
                    "one of SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, ...");
  }
  if (static_cast<int>(camera.params.size()) != n) {
    throw UserError(where, fmt::format("camera {} ({}) has the wrong number of parameters",
                                       camera.camera_id, camera.model),
                    std::to_string(camera.params.size()), std::to_string(n));
  }
  if (camera.width == 0 || camera.height == 0 || camera.width > (1u << 30) ||
      camera.height > (1u << 30)) {
    throw UserError(where, fmt::format("camera {} has an invalid image size", camera.camera_id),
                    fmt::format("{}x{}", camera.width, camera.height), "positive sizes");
  }
  for (double p : camera.params) {
    if (!std::isfinite(p)) {
      throw UserError(where, fmt::format("camera {} has a non-finite parameter", camera.camera_id),
                      fmt::format("{}", p), "finite numbers");
    }
  }
}

void CheckImage(const ColmapImage& image, const ColmapModel& model, const std::string& where) {
  if (!image.qvec.allFinite() || !image.tvec.allFinite()) {
    throw UserError(where, fmt::format("image {} (\"{}\") has a non-finite pose", image.image_id,
                                       image.name));
  }
  const double norm = image.qvec.norm();
  if (std::abs(norm - 1.0) > 1e-3) {
    throw UserError(where, fmt::format("image {} (\"{}\") has a non-unit quaternion (rotation "
                                       "is not orthonormal)", image.image_id, image.name),
                    fmt::format("|q| = {}", norm), "|q| = 1");
  }
  if (!model.cameras.count(image.camera_id)) {
    throw UserError(where, fmt::format("image {} (\"{}\") refers to unknown camera {}",
                                       image.image_id, image.name, image.camera_id));
  }
  if (image.name.empty()) {
    throw UserError(where, fmt::format("image {} has an empty name", image.image_id));
  }
}

void CheckModel(const ColmapModel& model, const std::string& where) {
  for (const auto& [id, cam] : model.cameras) CheckCamera(cam, where);
  for (const auto& [id, image] : model.images) CheckImage(image, model, where);
  for (const auto& [id, point] : model.points3D) {
    if (!point.xyz.allFinite()) {
      throw UserError(where, fmt::format("point3D {} has a non-finite position", id));
    }
    for (const auto& element : point.track) {
      if (model.images.count(element.image_id) == 0) {
        throw UserError(where, fmt::format("point3D {} has a track element of a missing image", id),
                        fmt::format("IMAGE_ID {}", element.image_id),
                        "an IMAGE_ID of images.txt / images.bin");
      }
    }
  }
}

// ------------------------------------------------------------------------------------------------
// Text format.

// Lines of a text file with their 1-based numbers, skipping blank and comment lines unless
// `keep_all`.
struct TextLines {
  std::string path;
  std::vector<std::pair<int, std::string>> lines;  // (line number, content)
};

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

TextLines ReadLines(const fs::path& path) {
  const std::string text = ReadFileToString(path);
  TextLines out;
  out.path = path.string();
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    out.lines.emplace_back(number, line);
  }
  return out;
}

bool IsSkippable(const std::string& line) {
  const std::string t = Trim(line);
  return t.empty() || t[0] == '#';
}

// Parses whitespace-separated tokens of a line with errors naming file:line.
class LineParser {
 public:
  LineParser(const TextLines& file, int number, const std::string& line)
      : where_(fmt::format("{}:{}", file.path, number)), in_(line) {}
  const std::string& where() const { return where_; }

  std::string Token(const char* what) {
    std::string t;
    if (!(in_ >> t)) throw UserError(where_, fmt::format("missing {}", what), "end of line");
    return t;
  }
  bool AtEnd() {
    in_ >> std::ws;
    return in_.eof();
  }
  double Double(const char* what) {
    const std::string t = Token(what);
    try {
      size_t pos = 0;
      const double v = std::stod(t, &pos);
      if (pos != t.size()) throw std::invalid_argument(t);
      return v;
    } catch (const std::exception&) {
      // std::stod rejects "nan"/"inf" only on some libcs; treat both as not-a-number below.
      if (t == "nan" || t == "NaN" || t == "-nan") return std::nan("");
      throw UserError(where_, fmt::format("{} is not a number", what), "\"" + t + "\"");
    }
  }
  template <typename T>
  T Integer(const char* what) {
    const std::string t = Token(what);
    try {
      size_t pos = 0;
      if constexpr (std::is_signed_v<T>) {
        const long long v = std::stoll(t, &pos);
        if (pos != t.size()) throw std::invalid_argument(t);
        if (v < std::numeric_limits<T>::min() || v > std::numeric_limits<T>::max()) {
          throw std::out_of_range(t);
        }
        return static_cast<T>(v);
      } else {
        if (!t.empty() && t[0] == '-') throw std::out_of_range(t);
        const unsigned long long v = std::stoull(t, &pos);
        if (pos != t.size()) throw std::invalid_argument(t);
        if (v > std::numeric_limits<T>::max()) throw std::out_of_range(t);
        return static_cast<T>(v);
      }
    } catch (const std::exception&) {
      throw UserError(where_, fmt::format("{} is not a valid integer", what), "\"" + t + "\"");
    }
  }
  std::string Rest() {
    std::string rest;
    std::getline(in_, rest);
    return Trim(rest);
  }

 private:
  std::string where_;
  std::istringstream in_;
};

std::map<uint32_t, ColmapCamera> ReadCamerasText(const fs::path& path) {
  const TextLines file = ReadLines(path);
  std::map<uint32_t, ColmapCamera> cameras;
  for (const auto& [number, line] : file.lines) {
    if (IsSkippable(line)) continue;
    LineParser p(file, number, line);
    ColmapCamera cam;
    cam.camera_id = p.Integer<uint32_t>("CAMERA_ID");
    cam.model = p.Token("MODEL");
    const int64_t w = p.Integer<int64_t>("WIDTH"), h = p.Integer<int64_t>("HEIGHT");
    if (w <= 0 || h <= 0) {
      throw UserError(p.where(), fmt::format("camera {} has an invalid image size", cam.camera_id),
                      fmt::format("{}x{}", w, h), "positive sizes");
    }
    cam.width = static_cast<uint64_t>(w);
    cam.height = static_cast<uint64_t>(h);
    const int n = ColmapNumParams(cam.model);
    if (n < 0) {
      throw UserError(p.where(), "unknown COLMAP camera model", "\"" + cam.model + "\"",
                      "one of SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, ...");
    }
    while (!p.AtEnd()) cam.params.push_back(p.Double("camera parameter"));
    CheckCamera(cam, p.where());
    if (!cameras.emplace(cam.camera_id, cam).second) {
      throw UserError(p.where(), "duplicate CAMERA_ID", std::to_string(cam.camera_id));
    }
  }
  return cameras;
}

std::map<uint32_t, ColmapImage> ReadImagesText(const fs::path& path) {
  const TextLines file = ReadLines(path);
  std::map<uint32_t, ColmapImage> images;
  for (size_t i = 0; i < file.lines.size(); ++i) {
    const auto& [number, line] = file.lines[i];
    if (IsSkippable(line)) continue;
    LineParser p(file, number, line);
    ColmapImage image;
    image.image_id = p.Integer<uint32_t>("IMAGE_ID");
    for (int k = 0; k < 4; ++k) image.qvec(k) = p.Double("quaternion component");
    for (int k = 0; k < 3; ++k) image.tvec(k) = p.Double("translation component");
    image.camera_id = p.Integer<uint32_t>("CAMERA_ID");
    image.name = p.Rest();
    if (image.name.empty()) throw UserError(p.where(), "missing NAME", "end of line");
    // The next line holds the 2D points (it may be empty), as COLMAP writes it.
    if (i + 1 < file.lines.size()) {
      ++i;
      const auto& [pnumber, pline] = file.lines[i];
      LineParser pp(file, pnumber, pline);
      if (Trim(pline).rfind('#', 0) == 0) {
        throw UserError(pp.where(), "expected the POINTS2D line of image " +
                                        std::to_string(image.image_id) + ", found a comment");
      }
      while (!pp.AtEnd()) {
        ColmapPoint2D pt;
        pt.x = pp.Double("POINTS2D x");
        pt.y = pp.Double("POINTS2D y");
        pt.point3D_id = pp.Integer<int64_t>("POINT3D_ID");
        image.points2D.push_back(pt);
      }
    }
    if (!images.emplace(image.image_id, image).second) {
      throw UserError(p.where(), "duplicate IMAGE_ID", std::to_string(image.image_id));
    }
  }
  return images;
}

std::map<uint64_t, ColmapPoint3D> ReadPoints3DText(const fs::path& path) {
  std::map<uint64_t, ColmapPoint3D> points;
  if (!fs::exists(path)) return points;  // a model without points is still usable
  const TextLines file = ReadLines(path);
  for (const auto& [number, line] : file.lines) {
    if (IsSkippable(line)) continue;
    LineParser p(file, number, line);
    ColmapPoint3D pt;
    pt.point3D_id = p.Integer<uint64_t>("POINT3D_ID");
    for (int k = 0; k < 3; ++k) pt.xyz(k) = p.Double("coordinate");
    for (int k = 0; k < 3; ++k) {
      const int c = p.Integer<int>("colour");
      if (c < 0 || c > 255) throw UserError(p.where(), "colour out of range", std::to_string(c), "0..255");
      pt.rgb(k) = static_cast<uint8_t>(c);
    }
    pt.error = p.Double("ERROR");
    while (!p.AtEnd()) {
      ColmapTrackElement el;
      el.image_id = p.Integer<uint32_t>("track IMAGE_ID");
      el.point2D_idx = p.Integer<uint32_t>("track POINT2D_IDX");
      pt.track.push_back(el);
    }
    if (!points.emplace(pt.point3D_id, pt).second) {
      throw UserError(p.where(), "duplicate POINT3D_ID", std::to_string(pt.point3D_id));
    }
  }
  return points;
}

// ------------------------------------------------------------------------------------------------
// Binary format (little-endian, as COLMAP writes it on x86).

class BinaryReader {
 public:
  explicit BinaryReader(const fs::path& path) : path_(path.string()), data_(ReadFileToString(path)) {}
  const std::string& path() const { return path_; }

  template <typename T>
  T Read(const char* what) {
    T v;
    if (pos_ + sizeof(T) > data_.size()) Truncated(what);
    std::memcpy(&v, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string ReadCString(const char* what) {
    const size_t end = data_.find('\0', pos_);
    if (end == std::string::npos) Truncated(what);
    std::string s = data_.substr(pos_, end - pos_);
    pos_ = end + 1;
    return s;
  }
  // Throws when `count` records of at least `min_bytes` cannot fit in the rest of the file (so a
  // corrupt count never triggers a huge allocation).
  void CheckCount(uint64_t count, size_t min_bytes, const char* what) {
    if (min_bytes > 0 && count > (data_.size() - pos_) / min_bytes) {
      throw UserError(path_, fmt::format("truncated or corrupt file: {} says {} records but only {} "
                                         "bytes remain", what, count, data_.size() - pos_));
    }
  }
  bool AtEnd() const { return pos_ == data_.size(); }
  size_t pos() const { return pos_; }
  [[noreturn]] void Truncated(const char* what) const {
    throw UserError(path_, fmt::format("truncated file: unexpected end while reading {} at byte {} "
                                       "(file size {})", what, pos_, data_.size()));
  }

 private:
  std::string path_;
  std::string data_;
  size_t pos_ = 0;
};

std::map<uint32_t, ColmapCamera> ReadCamerasBinary(const fs::path& path) {
  BinaryReader r(path);
  std::map<uint32_t, ColmapCamera> cameras;
  const uint64_t n = r.Read<uint64_t>("the number of cameras");
  r.CheckCount(n, 4 + 4 + 8 + 8, "the camera count");
  for (uint64_t i = 0; i < n; ++i) {
    ColmapCamera cam;
    cam.camera_id = r.Read<uint32_t>("CAMERA_ID");
    const int model_id = r.Read<int32_t>("MODEL_ID");
    cam.model = ColmapModelNameFromId(model_id);
    const std::string where = fmt::format("{}: camera {}", path.string(), cam.camera_id);
    if (cam.model.empty()) {
      throw UserError(where, "unknown COLMAP camera model id", std::to_string(model_id), "0..10");
    }
    cam.width = r.Read<uint64_t>("WIDTH");
    cam.height = r.Read<uint64_t>("HEIGHT");
    const int np = ColmapNumParams(cam.model);
    for (int k = 0; k < np; ++k) cam.params.push_back(r.Read<double>("camera parameters"));
    CheckCamera(cam, where);
    if (!cameras.emplace(cam.camera_id, cam).second) {
      throw UserError(where, "duplicate CAMERA_ID", std::to_string(cam.camera_id));
    }
  }
  if (!r.AtEnd()) {
    throw UserError(path.string(), "corrupt file: trailing bytes after the last camera",
                    fmt::format("{} cameras end at byte {}", n, r.pos()));
  }
  return cameras;
}

std::map<uint32_t, ColmapImage> ReadImagesBinary(const fs::path& path) {
  BinaryReader r(path);
  std::map<uint32_t, ColmapImage> images;
  const uint64_t n = r.Read<uint64_t>("the number of images");
  r.CheckCount(n, 4 + 7 * 8 + 4 + 1 + 8, "the image count");
  for (uint64_t i = 0; i < n; ++i) {
    ColmapImage image;
    image.image_id = r.Read<uint32_t>("IMAGE_ID");
    for (int k = 0; k < 4; ++k) image.qvec(k) = r.Read<double>("quaternion");
    for (int k = 0; k < 3; ++k) image.tvec(k) = r.Read<double>("translation");
    image.camera_id = r.Read<uint32_t>("CAMERA_ID");
    image.name = r.ReadCString("the image name");
    const uint64_t np = r.Read<uint64_t>("the number of 2D points");
    r.CheckCount(np, 24, "the 2D point count");
    image.points2D.resize(np);
    for (auto& pt : image.points2D) {
      pt.x = r.Read<double>("2D points");
      pt.y = r.Read<double>("2D points");
      const uint64_t id = r.Read<uint64_t>("2D points");
      pt.point3D_id = id == kInvalidPoint3DId ? -1 : static_cast<int64_t>(id);
    }
    if (!images.emplace(image.image_id, image).second) {
      throw UserError(path.string(), "duplicate IMAGE_ID", std::to_string(image.image_id));
    }
  }
  if (!r.AtEnd()) {
    throw UserError(path.string(), "corrupt file: trailing bytes after the last image",
                    fmt::format("{} images end at byte {}", n, r.pos()));
  }
  return images;
}

std::map<uint64_t, ColmapPoint3D> ReadPoints3DBinary(const fs::path& path) {
  std::map<uint64_t, ColmapPoint3D> points;
  if (!fs::exists(path)) return points;
  BinaryReader r(path);
  const uint64_t n = r.Read<uint64_t>("the number of points");
  r.CheckCount(n, 8 + 24 + 3 + 8 + 8, "the point count");
  for (uint64_t i = 0; i < n; ++i) {
    ColmapPoint3D pt;
    pt.point3D_id = r.Read<uint64_t>("POINT3D_ID");
    for (int k = 0; k < 3; ++k) pt.xyz(k) = r.Read<double>("point coordinates");
    for (int k = 0; k < 3; ++k) pt.rgb(k) = r.Read<uint8_t>("point colour");
    pt.error = r.Read<double>("point error");
    const uint64_t len = r.Read<uint64_t>("the track length");
    r.CheckCount(len, 8, "the track length");
    pt.track.resize(len);
    for (auto& el : pt.track) {
      el.image_id = r.Read<uint32_t>("track");
      el.point2D_idx = r.Read<uint32_t>("track");
    }
    if (!points.emplace(pt.point3D_id, pt).second) {
      throw UserError(path.string(), "duplicate POINT3D_ID", std::to_string(pt.point3D_id));
    }
  }
  if (!r.AtEnd()) {
    throw UserError(path.string(), "corrupt file: trailing bytes after the last point",
                    fmt::format("{} points end at byte {}", n, r.pos()));
  }
  return points;
}

template <typename T>
void Append(std::string* out, const T& v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

}  // namespace

ColmapModel ReadColmapModelText(const fs::path& dir) {
  RequireFile(dir / "cameras.txt", "COLMAP cameras.txt");
  RequireFile(dir / "images.txt", "COLMAP images.txt");
  ColmapModel model;
  model.cameras = ReadCamerasText(dir / "cameras.txt");
  model.images = ReadImagesText(dir / "images.txt");
  model.points3D = ReadPoints3DText(dir / "points3D.txt");
  CheckModel(model, (dir / "images.txt").string());
  return model;
}

ColmapModel ReadColmapModelBinary(const fs::path& dir) {
  RequireFile(dir / "cameras.bin", "COLMAP cameras.bin");
  RequireFile(dir / "images.bin", "COLMAP images.bin");
  ColmapModel model;
  model.cameras = ReadCamerasBinary(dir / "cameras.bin");
  model.images = ReadImagesBinary(dir / "images.bin");
  model.points3D = ReadPoints3DBinary(dir / "points3D.bin");
  CheckModel(model, (dir / "images.bin").string());
  return model;
}

ColmapModel ReadColmapModel(const fs::path& dir) {
  RequireDirectory(dir, "COLMAP model folder");
  std::error_code ec;
  if (fs::is_regular_file(dir / "cameras.bin", ec) && fs::is_regular_file(dir / "images.bin", ec)) {
    return ReadColmapModelBinary(dir);
  }
  if (fs::is_regular_file(dir / "cameras.txt", ec) && fs::is_regular_file(dir / "images.txt", ec)) {
    return ReadColmapModelText(dir);
  }
  throw UserError(dir.string(), "not a COLMAP model folder",
                  "", "cameras.bin + images.bin (+ points3D.bin) or the .txt files");
}

void WriteColmapModelText(const ColmapModel& model, const fs::path& dir) {
  std::string cams = "# Camera list with one line of data per camera:\n"
                     "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n";
  cams += fmt::format("# Number of cameras: {}\n", model.cameras.size());
  for (const auto& [id, c] : model.cameras) {
    cams += fmt::format("{} {} {} {}", id, c.model, c.width, c.height);
    for (double p : c.params) cams += fmt::format(" {}", p);
    cams += "\n";
  }
  std::string imgs = "# Image list with two lines of data per image:\n"
                     "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
                     "#   POINTS2D[] as (X, Y, POINT3D_ID)\n";
  imgs += fmt::format("# Number of images: {}\n", model.images.size());
  for (const auto& [id, im] : model.images) {
    imgs += fmt::format("{} {} {} {} {} {} {} {} {} {}\n", id, im.qvec(0), im.qvec(1), im.qvec(2),
                        im.qvec(3), im.tvec(0), im.tvec(1), im.tvec(2), im.camera_id, im.name);
    std::string pts;
    for (const auto& p : im.points2D) {
      if (!pts.empty()) pts += ' ';
      pts += fmt::format("{} {} {}", p.x, p.y, p.point3D_id);
    }
    imgs += pts + "\n";
  }
  std::string points = "# 3D point list with one line of data per point:\n"
                       "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n";
  points += fmt::format("# Number of points: {}\n", model.points3D.size());
  for (const auto& [id, p] : model.points3D) {
    points += fmt::format("{} {} {} {} {} {} {} {}", id, p.xyz(0), p.xyz(1), p.xyz(2), int(p.rgb(0)),
                          int(p.rgb(1)), int(p.rgb(2)), p.error);
    for (const auto& el : p.track) points += fmt::format(" {} {}", el.image_id, el.point2D_idx);
    points += "\n";
  }
  WriteFileAtomic(dir / "cameras.txt", cams);
  WriteFileAtomic(dir / "images.txt", imgs);
  WriteFileAtomic(dir / "points3D.txt", points);
}

void WriteColmapModelBinary(const ColmapModel& model, const fs::path& dir) {
  std::string cams, imgs, points;
  Append<uint64_t>(&cams, model.cameras.size());
  for (const auto& [id, c] : model.cameras) {
    const int model_id = ColmapModelIdFromName(c.model);
    THROW_CHECK_MSG(model_id >= 0, "unknown COLMAP model {}", c.model);
    THROW_CHECK_EQ(static_cast<int>(c.params.size()), ColmapNumParams(c.model));
    Append<uint32_t>(&cams, id);
    Append<int32_t>(&cams, model_id);
    Append<uint64_t>(&cams, c.width);
    Append<uint64_t>(&cams, c.height);
    for (double p : c.params) Append<double>(&cams, p);
  }
  Append<uint64_t>(&imgs, model.images.size());
  for (const auto& [id, im] : model.images) {
    Append<uint32_t>(&imgs, id);
    for (int k = 0; k < 4; ++k) Append<double>(&imgs, im.qvec(k));
    for (int k = 0; k < 3; ++k) Append<double>(&imgs, im.tvec(k));
    Append<uint32_t>(&imgs, im.camera_id);
    imgs += im.name;
    imgs += '\0';
    Append<uint64_t>(&imgs, im.points2D.size());
    for (const auto& p : im.points2D) {
      Append<double>(&imgs, p.x);
      Append<double>(&imgs, p.y);
      Append<uint64_t>(&imgs, p.point3D_id < 0 ? kInvalidPoint3DId : static_cast<uint64_t>(p.point3D_id));
    }
  }
  Append<uint64_t>(&points, model.points3D.size());
  for (const auto& [id, p] : model.points3D) {
    Append<uint64_t>(&points, id);
    for (int k = 0; k < 3; ++k) Append<double>(&points, p.xyz(k));
    for (int k = 0; k < 3; ++k) Append<uint8_t>(&points, p.rgb(k));
    Append<double>(&points, p.error);
    Append<uint64_t>(&points, p.track.size());
    for (const auto& el : p.track) {
      Append<uint32_t>(&points, el.image_id);
      Append<uint32_t>(&points, el.point2D_idx);
    }
  }
  WriteFileAtomic(dir / "cameras.bin", cams);
  WriteFileAtomic(dir / "images.bin", imgs);
  WriteFileAtomic(dir / "points3D.bin", points);
}

// ------------------------------------------------------------------------------------------------
// Conversion.

Camera CameraFromColmap(const ColmapCamera& c, const std::string& where) {
  const auto& p = c.params;
  const int w = static_cast<int>(c.width), h = static_cast<int>(c.height);
  const std::string cam_where = fmt::format("{}: camera {}", where, c.camera_id);
  if (ColmapNumParams(c.model) < 0) {
    throw UserError(cam_where, "unknown COLMAP camera model", "\"" + c.model + "\"");
  }
  if (static_cast<int>(p.size()) != ColmapNumParams(c.model)) {
    throw UserError(cam_where, "wrong number of camera parameters", std::to_string(p.size()),
                    std::to_string(ColmapNumParams(c.model)));
  }
  Camera cam;
  if (c.model == "SIMPLE_PINHOLE") {
    cam = Camera::Pinhole(w, h, p[0], p[0], p[1], p[2]);
  } else if (c.model == "PINHOLE") {
    cam = Camera::Pinhole(w, h, p[0], p[1], p[2], p[3]);
  } else if (c.model == "SIMPLE_RADIAL") {
    cam = Camera::OpenCV(w, h, p[0], p[0], p[1], p[2], p[3], 0, 0, 0);
  } else if (c.model == "RADIAL") {
    cam = Camera::OpenCV(w, h, p[0], p[0], p[1], p[2], p[3], p[4], 0, 0);
  } else if (c.model == "OPENCV") {
    cam = Camera::OpenCV(w, h, p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]);
  } else if (c.model == "FULL_OPENCV" && p[8] == 0 && p[9] == 0 && p[10] == 0 && p[11] == 0) {
    cam = Camera::OpenCV(w, h, p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]);
  } else {
    throw UserError(cam_where, "unsupported COLMAP camera model", "\"" + c.model + "\"",
                    "SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV (or FULL_OPENCV "
                    "with k3..k6 = 0)");
  }
  std::string error;
  if (!cam.IsValid(&error)) throw UserError(cam_where, error);
  return cam;
}

ColmapCamera ColmapFromCamera(const Camera& camera, uint32_t camera_id) {
  ColmapCamera c;
  c.camera_id = camera_id;
  c.width = static_cast<uint64_t>(camera.width);
  c.height = static_cast<uint64_t>(camera.height);
  if (camera.model == CameraModel::kPinhole) {
    c.model = "PINHOLE";
    c.params = {camera.fx, camera.fy, camera.cx, camera.cy};
  } else {
    c.model = "OPENCV";
    c.params = {camera.fx, camera.fy, camera.cx, camera.cy,
                camera.k1, camera.k2, camera.p1, camera.p2};
  }
  return c;
}

Dataset DatasetFromColmap(const ColmapModel& model, const fs::path& image_dir,
                          const std::string& where) {
  Dataset dataset;
  dataset.source_format = "colmap";
  dataset.convention = "cam_from_world, OpenCV camera axes (COLMAP qvec/tvec)";
  dataset.units = "unknown";
  std::map<uint32_t, int> camera_index;
  for (const auto& [id, c] : model.cameras) {
    camera_index[id] = static_cast<int>(dataset.cameras.size());
    dataset.cameras.push_back(CameraFromColmap(c, where));
  }
  std::vector<const ColmapImage*> images;
  for (const auto& [id, im] : model.images) images.push_back(&im);
  std::sort(images.begin(), images.end(),
            [](const ColmapImage* a, const ColmapImage* b) { return a->name < b->name; });
  for (const ColmapImage* im : images) {
    DatasetFrame frame;
    frame.name = im->name;
    frame.image_path = image_dir / im->name;
    const auto it = camera_index.find(im->camera_id);
    if (it == camera_index.end()) {
      throw UserError(where, fmt::format("image {} (\"{}\") refers to unknown camera {}",
                                         im->image_id, im->name, im->camera_id));
    }
    frame.camera_index = it->second;
    frame.cam_from_world = im->cam_from_world();
    dataset.frames.push_back(frame);
  }
  for (const auto& [id, p] : model.points3D) dataset.points_in_world.push_back(p.xyz);
  return dataset;
}

ColmapModel ColmapFromDataset(const Dataset& dataset, const fs::path& image_dir) {
  ColmapModel model;
  for (size_t i = 0; i < dataset.cameras.size(); ++i) {
    const uint32_t id = static_cast<uint32_t>(i + 1);
    model.cameras[id] = ColmapFromCamera(dataset.cameras[i], id);
  }
  for (size_t i = 0; i < dataset.frames.size(); ++i) {
    const DatasetFrame& f = dataset.frames[i];
    ColmapImage im;
    im.image_id = static_cast<uint32_t>(i + 1);
    const Eigen::Quaterniond& q = f.cam_from_world.rotation;
    im.qvec = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
    im.tvec = f.cam_from_world.translation;
    im.camera_id = static_cast<uint32_t>(f.camera_index + 1);
    im.name = image_dir.empty() ? f.name
                                : fs::path(f.image_path).lexically_relative(image_dir).generic_string();
    if (im.name.empty()) im.name = f.name;
    model.images[im.image_id] = im;
  }
  for (size_t i = 0; i < dataset.points_in_world.size(); ++i) {
    ColmapPoint3D p;
    p.point3D_id = i + 1;
    p.xyz = dataset.points_in_world[i];
    p.rgb.setConstant(128);
    model.points3D[p.point3D_id] = p;
  }
  return model;
}

}  // namespace plantnerf
