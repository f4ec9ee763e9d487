#include "core/io/mesh_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <string_view>

#include "core/util/check.h"
#include "core/util/file.h"

namespace plantnerf {
namespace {

namespace fs = std::filesystem;

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool ParsePlyType(const std::string& name, PlyType* type) {
  static const std::pair<const char*, PlyType> kTypes[] = {
      {"char", PlyType::kInt8},     {"int8", PlyType::kInt8},       {"uchar", PlyType::kUint8},
      {"uint8", PlyType::kUint8},   {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16}, {"uint16", PlyType::kUint16},   {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},   {"uint", PlyType::kUint32},     {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32}, {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64}};
  for (const auto& [n, t] : kTypes) {
    if (name == n) {
      *type = t;
      return true;
    }
  }
  return false;
}

size_t PlyTypeSize(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8: return 1;
    case PlyType::kInt16:
    case PlyType::kUint16: return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 0;
}

bool IsIntegerType(PlyType t) { return t != PlyType::kFloat32 && t != PlyType::kFloat64; }

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};

struct PlyElement {
  std::string name;
  int64_t count = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyFormat { kAscii, kBinaryLittle, kBinaryBig };

// Sequential reader over the PLY body, for any of the three encodings.
class PlyBodyReader {
 public:
  PlyBodyReader(const std::string& data, size_t offset, PlyFormat format, const fs::path& path)
      : data_(data), pos_(offset), format_(format), path_(path) {}

  double Read(PlyType type) {
    if (format_ == PlyFormat::kAscii) return ReadAscii();
    const size_t n = PlyTypeSize(type);
    if (pos_ + n > data_.size()) {
      throw UserError(path_.string(), "truncated PLY file", fmt::format("{} bytes", data_.size()),
                      "the number of elements the header declares");
    }
    unsigned char bytes[8];
    std::memcpy(bytes, data_.data() + pos_, n);
    pos_ += n;
    const bool swap = (format_ == PlyFormat::kBinaryBig) == (std::endian::native == std::endian::little);
    if (swap) std::reverse(bytes, bytes + n);
    switch (type) {
      case PlyType::kInt8: { int8_t v; std::memcpy(&v, bytes, 1); return v; }
      case PlyType::kUint8: { uint8_t v; std::memcpy(&v, bytes, 1); return v; }
      case PlyType::kInt16: { int16_t v; std::memcpy(&v, bytes, 2); return v; }
      case PlyType::kUint16: { uint16_t v; std::memcpy(&v, bytes, 2); return v; }
      case PlyType::kInt32: { int32_t v; std::memcpy(&v, bytes, 4); return v; }
      case PlyType::kUint32: { uint32_t v; std::memcpy(&v, bytes, 4); return v; }
      case PlyType::kFloat32: { float v; std::memcpy(&v, bytes, 4); return v; }
      case PlyType::kFloat64: { double v; std::memcpy(&v, bytes, 8); return v; }
    }
    return 0.0;
  }

 private:
  double ReadAscii() {
    while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    if (pos_ >= data_.size()) {
      throw UserError(path_.string(), "truncated PLY file (ASCII body ends early)", "",
                      "the number of values the header declares");
    }
    const size_t start = pos_;
    while (pos_ < data_.size() && !std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    const std::string token = data_.substr(start, pos_ - start);
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0') {
      throw UserError(path_.string(), "bad number in PLY body", token, "a number");
    }
    return v;
  }

  const std::string& data_;
  size_t pos_;
  PlyFormat format_;
  fs::path path_;
};

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

void WritePly(const fs::path& path, const TriangleMesh& mesh, const PlyWriteOptions& options) {
  std::string why;
  if (!mesh.IsConsistent(&why)) {
    throw UserError(path.string(), "cannot write an inconsistent mesh", why, "matching array sizes");
  }
  const bool normals = options.write_normals && !mesh.vertex_normals.empty();
  const bool colors = !mesh.vertex_colors.empty();
  const bool uvs = options.write_uvs && !mesh.vertex_uvs.empty();
  const bool labels = !mesh.face_labels.empty();
  std::string out;
  out += "ply\n";
  out += options.binary ? "format binary_little_endian 1.0\n" : "format ascii 1.0\n";
  out += "comment written by UA-PlantNeRF\n";
  for (const auto& c : options.comments) out += "comment " + c + "\n";
  out += fmt::format("element vertex {}\n", mesh.NumVertices());
  out += "property float x\nproperty float y\nproperty float z\n";
  if (normals) out += "property float nx\nproperty float ny\nproperty float nz\n";
  if (colors) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (uvs) out += "property float s\nproperty float t\n";
  for (const auto& [name, values] : mesh.vertex_scalars) out += "property float " + name + "\n";
  out += fmt::format("element face {}\n", mesh.NumFaces());
  out += "property list uchar int vertex_indices\n";
  if (labels) out += "property int " + options.face_label_name + "\n";
  out += "end_header\n";

  std::vector<const std::vector<float>*> scalars;
  for (const auto& [name, values] : mesh.vertex_scalars) scalars.push_back(&values);
  auto to_u8 = [](float c) {
    return static_cast<uint8_t>(std::clamp(std::lround(c * 255.0f), 0L, 255L));
  };
  if (options.binary) {
    static_assert(std::endian::native == std::endian::little, "binary PLY writer assumes little endian");
    auto put = [&out](const auto& v) { out.append(reinterpret_cast<const char*>(&v), sizeof(v)); };
    for (size_t i = 0; i < mesh.NumVertices(); ++i) {
      for (int k = 0; k < 3; ++k) put(mesh.vertices[i][k]);
      if (normals) for (int k = 0; k < 3; ++k) put(mesh.vertex_normals[i][k]);
      if (colors) for (int k = 0; k < 3; ++k) put(to_u8(mesh.vertex_colors[i][k]));
      if (uvs) for (int k = 0; k < 2; ++k) put(mesh.vertex_uvs[i][k]);
      for (const auto* s : scalars) put((*s)[i]);
    }
    for (size_t f = 0; f < mesh.NumFaces(); ++f) {
      put(static_cast<uint8_t>(3));
      for (int k = 0; k < 3; ++k) put(static_cast<int32_t>(mesh.faces[f][k]));
      if (labels) put(static_cast<int32_t>(mesh.face_labels[f]));
    }
  } else {
    for (size_t i = 0; i < mesh.NumVertices(); ++i) {
      const auto& v = mesh.vertices[i];
      out += fmt::format("{} {} {}", v.x(), v.y(), v.z());
      if (normals) {
        const auto& n = mesh.vertex_normals[i];
        out += fmt::format(" {} {} {}", n.x(), n.y(), n.z());
      }
      if (colors) {
        const auto& c = mesh.vertex_colors[i];
        out += fmt::format(" {} {} {}", to_u8(c.x()), to_u8(c.y()), to_u8(c.z()));
      }
      if (uvs) out += fmt::format(" {} {}", mesh.vertex_uvs[i].x(), mesh.vertex_uvs[i].y());
      for (const auto* s : scalars) out += fmt::format(" {}", (*s)[i]);
      out += "\n";
    }
    for (size_t f = 0; f < mesh.NumFaces(); ++f) {
      const auto& t = mesh.faces[f];
      out += fmt::format("3 {} {} {}", t[0], t[1], t[2]);
      if (labels) out += fmt::format(" {}", mesh.face_labels[f]);
      out += "\n";
    }
  }
  WriteFileAtomic(path, out);
}

TriangleMesh ReadPly(const fs::path& path, const std::string& face_label_name) {
  const std::string data = ReadFileToString(path);
  const std::string where = path.string();
  // Header.
  size_t pos = 0;
  auto next_line = [&](std::string* line) {
    if (pos >= data.size()) return false;
    size_t end = data.find('\n', pos);
    if (end == std::string::npos) end = data.size();
    *line = data.substr(pos, end - pos);
    if (!line->empty() && line->back() == '\r') line->pop_back();
    pos = end + 1;
    return true;
  };
  std::string line;
  if (!next_line(&line) || line != "ply") {
    throw UserError(where, "not a PLY file (first line is not 'ply')", line.substr(0, 40), "ply");
  }
  PlyFormat format = PlyFormat::kAscii;
  bool have_format = false;
  bool have_end = false;
  std::vector<PlyElement> elements;
  while (next_line(&line)) {
    std::istringstream ss(line);
    std::string word;
    ss >> word;
    if (word == "format") {
      std::string f;
      ss >> f;
      if (f == "ascii") format = PlyFormat::kAscii;
      else if (f == "binary_little_endian") format = PlyFormat::kBinaryLittle;
      else if (f == "binary_big_endian") format = PlyFormat::kBinaryBig;
      else throw UserError(where, "unknown PLY format", f, "ascii, binary_little_endian or binary_big_endian");
      have_format = true;
    } else if (word == "element") {
      PlyElement e;
      if (!(ss >> e.name >> e.count) || e.count < 0) {
        throw UserError(where, "bad PLY element line", line, "element <name> <count>");
      }
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) throw UserError(where, "PLY property before any element", line, "");
      PlyProperty p;
      std::string type;
      ss >> type;
      if (type == "list") {
        std::string count_type, item_type;
        ss >> count_type >> item_type >> p.name;
        p.is_list = true;
        if (!ParsePlyType(count_type, &p.count_type) || !ParsePlyType(item_type, &p.type)) {
          throw UserError(where, "unknown PLY list type", line, "list <int type> <type> <name>");
        }
      } else {
        ss >> p.name;
        if (!ParsePlyType(type, &p.type)) {
          throw UserError(where, "unknown PLY property type", type, "char/uchar/short/ushort/int/uint/float/double");
        }
      }
      if (p.name.empty()) throw UserError(where, "PLY property without a name", line, "");
      elements.back().properties.push_back(p);
    } else if (word == "end_header") {
      have_end = true;
      break;
    } else if (word == "comment" || word == "obj_info" || word.empty()) {
      continue;
    } else {
      throw UserError(where, "unknown PLY header line", line, "format/element/property/comment/end_header");
    }
  }
  if (!have_format || !have_end) {
    throw UserError(where, "incomplete PLY header", have_format ? "no end_header" : "no format line",
                    "a header with format and end_header");
  }

  TriangleMesh mesh;
  PlyBodyReader reader(data, pos, format, path);
  for (const auto& e : elements) {
    if (e.name == "vertex") {
      // Map properties to destinations.
      std::vector<int> role(e.properties.size(), -1);  // 0..2 xyz, 3..5 normal, 6..8 rgb, 9..10 uv, 100+ scalar
      std::vector<std::string> scalar_names;
      bool has_normal = false, has_color = false, has_uv = false;
      for (size_t i = 0; i < e.properties.size(); ++i) {
        const std::string& n = e.properties[i].name;
        if (e.properties[i].is_list) continue;
        if (n == "x") role[i] = 0;
        else if (n == "y") role[i] = 1;
        else if (n == "z") role[i] = 2;
        // Any one component allocates its array (a file may carry "ny" without "nx").
        else if (n == "nx") { role[i] = 3; has_normal = true; }
        else if (n == "ny") { role[i] = 4; has_normal = true; }
        else if (n == "nz") { role[i] = 5; has_normal = true; }
        else if (n == "red" || n == "r") { role[i] = 6; has_color = true; }
        else if (n == "green" || n == "g") { role[i] = 7; has_color = true; }
        else if (n == "blue" || n == "b") { role[i] = 8; has_color = true; }
        else if (n == "s" || n == "u" || n == "texture_u") { role[i] = 9; has_uv = true; }
        else if (n == "t" || n == "v" || n == "texture_v") { role[i] = 10; has_uv = true; }
        else if (n == "alpha" || n == "a") role[i] = -1;
        else { role[i] = 100 + static_cast<int>(scalar_names.size()); scalar_names.push_back(n); }
      }
      if (std::count(role.begin(), role.end(), 0) + std::count(role.begin(), role.end(), 1) +
              std::count(role.begin(), role.end(), 2) != 3) {
        throw UserError(where, "PLY vertex element lacks x, y or z", "", "float x, y, z properties");
      }
      mesh.vertices.resize(e.count);
      if (has_normal) mesh.vertex_normals.assign(e.count, Eigen::Vector3f::Zero());
      if (has_color) mesh.vertex_colors.assign(e.count, Eigen::Vector3f::Ones());
      if (has_uv) mesh.vertex_uvs.assign(e.count, Eigen::Vector2f::Zero());
      std::vector<std::vector<float>*> scalars;
      for (const auto& n : scalar_names) {
        auto& v = mesh.vertex_scalars[n];
        v.assign(e.count, 0.0f);
        scalars.push_back(&v);
      }
      for (int64_t i = 0; i < e.count; ++i) {
        for (size_t p = 0; p < e.properties.size(); ++p) {
          const auto& prop = e.properties[p];
          if (prop.is_list) {
            const int64_t n = static_cast<int64_t>(reader.Read(prop.count_type));
            for (int64_t k = 0; k < n; ++k) reader.Read(prop.type);
            continue;
          }
          const double v = reader.Read(prop.type);
          const int r = role[p];
          if (r >= 0 && r <= 2) mesh.vertices[i][r] = static_cast<float>(v);
          else if (r >= 3 && r <= 5) mesh.vertex_normals[i][r - 3] = static_cast<float>(v);
          else if (r >= 6 && r <= 8) {
            mesh.vertex_colors[i][r - 6] =
                static_cast<float>(IsIntegerType(prop.type) ? v / 255.0 : v);
          } else if (r >= 9 && r <= 10) mesh.vertex_uvs[i][r - 9] = static_cast<float>(v);
          else if (r >= 100) (*scalars[r - 100])[i] = static_cast<float>(v);
        }
      }
    } else if (e.name == "face") {
      int list_index = -1;
      int label_index = -1;
      for (size_t p = 0; p < e.properties.size(); ++p) {
        const auto& prop = e.properties[p];
        if (prop.is_list && (prop.name == "vertex_indices" || prop.name == "vertex_index")) list_index = static_cast<int>(p);
        if (!prop.is_list && prop.name == face_label_name) label_index = static_cast<int>(p);
      }
      if (list_index < 0) {
        throw UserError(where, "PLY face element lacks a vertex_indices list", "", "property list uchar int vertex_indices");
      }
      mesh.faces.reserve(e.count);
      for (int64_t i = 0; i < e.count; ++i) {
        int label = 0;
        std::vector<int> poly;
        for (size_t p = 0; p < e.properties.size(); ++p) {
          const auto& prop = e.properties[p];
          if (prop.is_list) {
            const double n = reader.Read(prop.count_type);
            if (n < 0 || n > 1e6) throw UserError(where, "bad PLY face vertex count", fmt::format("{}", n), "3 or more");
            for (int64_t k = 0; k < static_cast<int64_t>(n); ++k) {
              const double idx = reader.Read(prop.type);
              if (static_cast<int>(p) == list_index) poly.push_back(static_cast<int>(idx));
            }
          } else {
            const double v = reader.Read(prop.type);
            if (static_cast<int>(p) == label_index) label = static_cast<int>(v);
          }
        }
        if (poly.size() < 3) throw UserError(where, fmt::format("face {} has fewer than 3 vertices", i), fmt::format("{}", poly.size()), "3 or more");
        for (size_t k = 1; k + 1 < poly.size(); ++k) {
          mesh.faces.emplace_back(poly[0], poly[k], poly[k + 1]);
          if (label_index >= 0) mesh.face_labels.push_back(label);
        }
      }
    } else {
      for (int64_t i = 0; i < e.count; ++i) {
        for (const auto& prop : e.properties) {
          if (prop.is_list) {
            const int64_t n = static_cast<int64_t>(reader.Read(prop.count_type));
            for (int64_t k = 0; k < n; ++k) reader.Read(prop.type);
          } else {
            reader.Read(prop.type);
          }
        }
      }
    }
  }
  std::string why;
  if (!mesh.IsConsistent(&why)) {
    throw UserError(where, "PLY mesh is inconsistent", why, "face indices within the vertex count");
  }
  return mesh;
}

TriangleMesh ReadObj(const fs::path& path, std::vector<std::string>* object_names) {
  const std::string data = ReadFileToString(path);
  const std::string where = path.string();
  TriangleMesh mesh;
  std::vector<Eigen::Vector3f> colors;
  std::vector<std::string> names;
  int current = -1;
  std::istringstream in(data);
  std::string line;
  int line_no = 0;
  auto parse_index = [&](const std::string& token, int count) {
    const std::string first = token.substr(0, token.find('/'));
    char* end = nullptr;
    const long idx = std::strtol(first.c_str(), &end, 10);
    if (first.empty() || *end != '\0' || idx == 0) {
      throw UserError(fmt::format("{}:{}", where, line_no), "bad OBJ face index", token, "a non-zero integer");
    }
    const long resolved = idx > 0 ? idx - 1 : count + idx;
    if (resolved < 0 || resolved >= count) {
      throw UserError(fmt::format("{}:{}", where, line_no), "OBJ face index out of range", token,
                      fmt::format("1..{}", count));
    }
    return static_cast<int>(resolved);
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ss(line);
    std::string tag;
    ss >> tag;
    if (tag == "v") {
      std::vector<double> vals;
      double x;
      while (ss >> x) vals.push_back(x);
      if (vals.size() < 3 || !std::isfinite(vals[0]) || !std::isfinite(vals[1]) || !std::isfinite(vals[2])) {
        throw UserError(fmt::format("{}:{}", where, line_no), "bad OBJ vertex", line, "v x y z [r g b]");
      }
      mesh.vertices.emplace_back(vals[0], vals[1], vals[2]);
      if (vals.size() >= 6) colors.emplace_back(vals[3], vals[4], vals[5]);
    } else if (tag == "o" || tag == "g") {
      std::string name;
      std::getline(ss >> std::ws, name);
      if (name.empty()) name = "unnamed";
      auto it = std::find(names.begin(), names.end(), name);
      if (it == names.end()) {
        names.push_back(name);
        current = static_cast<int>(names.size()) - 1;
      } else {
        current = static_cast<int>(it - names.begin());
      }
    } else if (tag == "f") {
      std::vector<int> poly;
      std::string token;
      while (ss >> token) poly.push_back(parse_index(token, static_cast<int>(mesh.vertices.size())));
      if (poly.size() < 3) {
        throw UserError(fmt::format("{}:{}", where, line_no), "OBJ face with fewer than 3 vertices", line, "f a b c ...");
      }
      if (current < 0) {
        names.insert(names.begin(), "default");
        current = 0;
      }
      for (size_t k = 1; k + 1 < poly.size(); ++k) {
        mesh.faces.emplace_back(poly[0], poly[k], poly[k + 1]);
        mesh.face_labels.push_back(current);
      }
    }
  }
  if (mesh.vertices.empty()) throw UserError(where, "OBJ file has no vertices", "", "v lines");
  if (colors.size() == mesh.vertices.size()) mesh.vertex_colors = colors;
  if (object_names) *object_names = names;
  return mesh;
}

OrganLabel OrganLabelFromName(const std::string& name) {
  const std::string n = Lower(name);
  auto has = [&](std::string_view w) { return n.find(w) != std::string::npos; };
  if (has("leaf") || has("leaves")) return OrganLabel::kLeaf;
  if (has("stem") || has("petiole") || has("pedicel") || has("branch")) return OrganLabel::kStem;
  if (has("fruit") || has("flower")) return OrganLabel::kFruit;
  return OrganLabel::kBackground;
}

void ObjectLabelsToOrganLabels(const std::vector<std::string>& object_names, TriangleMesh* mesh) {
  for (int& label : mesh->face_labels) {
    THROW_CHECK_LT(label, static_cast<int>(object_names.size()));
    label = static_cast<int>(OrganLabelFromName(object_names[label]));
  }
}

}  // namespace plantnerf
