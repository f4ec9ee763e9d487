// The only translation unit that instantiates tinygltf. We store no images, so stb_image is not
// needed (TINYGLTF_NO_STB_IMAGE*, TINYGLTF_NO_EXTERNAL_IMAGE); JSON is the system nlohmann_json.
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include "core/io/gltf_io.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <sstream>

#include <fmt/format.h>

#include "core/util/check.h"
#include "core/util/file.h"

namespace plantnerf {
namespace {

tinygltf::Value ToValue(const Json& j) {
  if (j.is_object()) {
    tinygltf::Value::Object object;
    for (auto it = j.begin(); it != j.end(); ++it) object[it.key()] = ToValue(it.value());
    return tinygltf::Value(std::move(object));
  }
  if (j.is_array()) {
    tinygltf::Value::Array array;
    for (const auto& x : j) array.push_back(ToValue(x));
    return tinygltf::Value(std::move(array));
  }
  if (j.is_boolean()) return tinygltf::Value(j.get<bool>());
  if (j.is_number_integer()) return tinygltf::Value(static_cast<int>(j.get<int64_t>()));
  if (j.is_number()) return tinygltf::Value(j.get<double>());
  if (j.is_string()) return tinygltf::Value(j.get<std::string>());
  return tinygltf::Value();
}

Json FromValue(const tinygltf::Value& v) {
  if (v.IsObject()) {
    Json j = Json::object();
    for (const auto& key : v.Keys()) j[key] = FromValue(v.Get(key));
    return j;
  }
  if (v.IsArray()) {
    Json j = Json::array();
    for (size_t i = 0; i < v.ArrayLen(); ++i) j.push_back(FromValue(v.Get(static_cast<int>(i))));
    return j;
  }
  if (v.IsBool()) return v.Get<bool>();
  if (v.IsInt()) return v.Get<int>();
  if (v.IsNumber()) return v.GetNumberAsDouble();
  if (v.IsString()) return v.Get<std::string>();
  return nullptr;
}

// Appends `bytes` to the buffer (4-byte aligned) as a new buffer view; returns its index.
int AddBufferView(tinygltf::Model* model, const void* bytes, size_t size, int target) {
  auto& data = model->buffers[0].data;
  while (data.size() % 4) data.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = data.size();
  view.byteLength = size;
  view.target = target;
  const auto* p = static_cast<const unsigned char*>(bytes);
  data.insert(data.end(), p, p + size);
  model->bufferViews.push_back(view);
  return static_cast<int>(model->bufferViews.size()) - 1;
}

int AddAccessor(tinygltf::Model* model, int view, int component_type, int type, size_t count,
                std::vector<double> min_values = {}, std::vector<double> max_values = {}) {
  tinygltf::Accessor accessor;
  accessor.bufferView = view;
  accessor.byteOffset = 0;
  accessor.componentType = component_type;
  accessor.type = type;
  accessor.count = count;
  accessor.minValues = std::move(min_values);
  accessor.maxValues = std::move(max_values);
  model->accessors.push_back(accessor);
  return static_cast<int>(model->accessors.size()) - 1;
}

int AddVec3(tinygltf::Model* model, const std::vector<Eigen::Vector3f>& values, bool with_bounds) {
  std::vector<float> flat(values.size() * 3);
  for (size_t i = 0; i < values.size(); ++i) {
    for (int k = 0; k < 3; ++k) flat[3 * i + k] = values[i][k];
  }
  const int view = AddBufferView(model, flat.data(), flat.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER);
  std::vector<double> lo, hi;
  if (with_bounds) {
    lo.assign(3, 0.0);
    hi.assign(3, 0.0);
    for (int k = 0; k < 3; ++k) {
      float a = values[0][k], b = values[0][k];
      for (const auto& v : values) {
        a = std::min(a, v[k]);
        b = std::max(b, v[k]);
      }
      lo[k] = a;
      hi[k] = b;
    }
  }
  return AddAccessor(model, view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, values.size(), lo, hi);
}

// Reads accessor `index` as floats (normalised integers scaled to [0,1]); `components` per element.
std::vector<float> ReadAccessor(const tinygltf::Model& model, int index, int* components,
                                const std::string& where) {
  if (index < 0 || index >= static_cast<int>(model.accessors.size())) {
    throw UserError(where, "accessor index out of range", std::to_string(index));
  }
  const tinygltf::Accessor& a = model.accessors[index];
  const int nc = tinygltf::GetNumComponentsInType(a.type);
  const int cs = tinygltf::GetComponentSizeInBytes(a.componentType);
  if (nc <= 0 || cs <= 0 || a.bufferView < 0 ||
      a.bufferView >= static_cast<int>(model.bufferViews.size())) {
    throw UserError(where, "unsupported accessor", std::to_string(index));
  }
  const tinygltf::BufferView& view = model.bufferViews[a.bufferView];
  if (view.buffer < 0 || view.buffer >= static_cast<int>(model.buffers.size())) {
    throw UserError(where, "buffer index out of range", std::to_string(view.buffer));
  }
  const auto& data = model.buffers[view.buffer].data;
  const size_t stride = view.byteStride ? view.byteStride : static_cast<size_t>(nc * cs);
  const size_t begin = view.byteOffset + a.byteOffset;
  if (a.count > 0 && begin + stride * (a.count - 1) + nc * cs > data.size()) {
    throw UserError(where, "accessor reads past the end of its buffer", std::to_string(index));
  }
  std::vector<float> out(a.count * nc);
  for (size_t i = 0; i < a.count; ++i) {
    const unsigned char* p = data.data() + begin + stride * i;
    for (int k = 0; k < nc; ++k) {
      const unsigned char* q = p + k * cs;
      float v = 0.0f;
      switch (a.componentType) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: std::memcpy(&v, q, 4); break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: v = *q / (a.normalized ? 255.0f : 1.0f); break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
          uint16_t s;
          std::memcpy(&s, q, 2);
          v = s / (a.normalized ? 65535.0f : 1.0f);
          break;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
          uint32_t s;
          std::memcpy(&s, q, 4);
          v = static_cast<float>(s);
          break;
        }
        default:
          throw UserError(where, "unsupported component type", std::to_string(a.componentType),
                          "float, unsigned byte/short/int");
      }
      out[i * nc + k] = v;
    }
  }
  *components = nc;
  return out;
}

std::vector<uint32_t> ReadIndices(const tinygltf::Model& model, int index, const std::string& where) {
  const tinygltf::Accessor& a = model.accessors.at(index);
  const tinygltf::BufferView& view = model.bufferViews.at(a.bufferView);
  const auto& data = model.buffers.at(view.buffer).data;
  const int cs = tinygltf::GetComponentSizeInBytes(a.componentType);
  const size_t stride = view.byteStride ? view.byteStride : cs;
  const size_t begin = view.byteOffset + a.byteOffset;
  if (a.count > 0 && begin + stride * (a.count - 1) + cs > data.size()) {
    throw UserError(where, "index accessor reads past the end of its buffer");
  }
  std::vector<uint32_t> out(a.count);
  for (size_t i = 0; i < a.count; ++i) {
    const unsigned char* q = data.data() + begin + stride * i;
    if (cs == 1) {
      out[i] = *q;
    } else if (cs == 2) {
      uint16_t s;
      std::memcpy(&s, q, 2);
      out[i] = s;
    } else {
      std::memcpy(&out[i], q, 4);
    }
  }
  return out;
}

}  // namespace

std::string GltfAttributeName(const std::string& scalar_name) {
  std::string out = "_";
  for (char c : scalar_name) out += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

std::string ScalarNameFromGltfAttribute(const std::string& attribute) {
  std::string out;
  for (size_t i = attribute.rfind('_', 0) == 0 ? 1 : 0; i < attribute.size(); ++i) {
    out += static_cast<char>(std::tolower(static_cast<unsigned char>(attribute[i])));
  }
  return out;
}

void WriteGlb(const std::filesystem::path& path, const TriangleMesh& mesh,
              const GltfWriteOptions& options) {
  std::string error;
  if (!mesh.IsConsistent(&error)) throw UserError(path.string(), "inconsistent mesh: " + error);
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = options.generator;
  Json extras = {{"units", options.units}, {"up_axis", options.up_axis}};
  for (auto it = options.extras.begin(); it != options.extras.end(); ++it) extras[it.key()] = it.value();
  model.asset.extras = ToValue(extras);
  model.buffers.emplace_back();
  tinygltf::Node node;
  node.name = "plant";
  if (!mesh.faces.empty()) {
    tinygltf::Primitive primitive;
    primitive.mode = TINYGLTF_MODE_TRIANGLES;
    primitive.attributes["POSITION"] = AddVec3(&model, mesh.vertices, true);
    if (options.write_normals && !mesh.vertex_normals.empty()) {
      std::vector<Eigen::Vector3f> normals = mesh.vertex_normals;
      for (auto& n : normals) {
        const float len = n.norm();
        n = (std::isfinite(len) && len > 0.0f) ? Eigen::Vector3f(n / len) : Eigen::Vector3f::UnitZ();
      }
      primitive.attributes["NORMAL"] = AddVec3(&model, normals, false);
    }
    if (!mesh.vertex_colors.empty()) {
      std::vector<Eigen::Vector3f> colors = mesh.vertex_colors;
      for (auto& c : colors) c = c.cwiseMax(0.0f).cwiseMin(1.0f);
      primitive.attributes["COLOR_0"] = AddVec3(&model, colors, false);
    }
    for (const auto& [name, values] : mesh.vertex_scalars) {
      const int view = AddBufferView(&model, values.data(), values.size() * sizeof(float),
                                     TINYGLTF_TARGET_ARRAY_BUFFER);
      primitive.attributes[GltfAttributeName(name)] =
          AddAccessor(&model, view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, values.size());
    }
    std::vector<uint32_t> indices;
    indices.reserve(mesh.faces.size() * 3);
    for (const auto& f : mesh.faces) {
      for (int k = 0; k < 3; ++k) indices.push_back(static_cast<uint32_t>(f[k]));
    }
    const int view = AddBufferView(&model, indices.data(), indices.size() * 4,
                                   TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    primitive.indices = AddAccessor(&model, view, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
                                    TINYGLTF_TYPE_SCALAR, indices.size());
    tinygltf::Mesh gltf_mesh;
    gltf_mesh.name = "plant";
    gltf_mesh.primitives.push_back(primitive);
    model.meshes.push_back(gltf_mesh);
    node.mesh = 0;
  }
  while (model.buffers[0].data.size() % 4) model.buffers[0].data.push_back(0);
  if (model.buffers[0].data.empty()) model.buffers.clear();
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  tinygltf::TinyGLTF writer;
  std::ostringstream stream;
  if (!writer.WriteGltfSceneToStream(&model, stream, /*prettyPrint=*/false, /*writeBinary=*/true)) {
    throw UserError(path.string(), "tinygltf could not serialise the mesh");
  }
  WriteFileAtomic(path, stream.str());
}

TriangleMesh ReadGltf(const std::filesystem::path& path, Json* asset_extras) {
  const std::string where = path.string();
  if (!std::filesystem::is_regular_file(path)) throw UserError(where, "file not found");
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  const bool ok = ext == ".gltf" ? loader.LoadASCIIFromFile(&model, &err, &warn, where)
                                 : loader.LoadBinaryFromFile(&model, &err, &warn, where);
  if (!ok) throw UserError(where, "not a readable glTF file: " + err, "", "glTF 2.0 (.glb or .gltf)");
  if (asset_extras) *asset_extras = FromValue(model.asset.extras);
  TriangleMesh mesh;
  if (model.meshes.empty() || model.meshes[0].primitives.empty()) return mesh;
  const tinygltf::Primitive& p = model.meshes[0].primitives[0];
  if (p.mode != TINYGLTF_MODE_TRIANGLES && p.mode != -1) {
    throw UserError(where, "primitive is not a triangle list", std::to_string(p.mode), "4 (TRIANGLES)");
  }
  auto position = p.attributes.find("POSITION");
  if (position == p.attributes.end()) throw UserError(where, "primitive has no POSITION");
  int nc = 0;
  const std::vector<float> xyz = ReadAccessor(model, position->second, &nc, where);
  if (nc != 3) throw UserError(where, "POSITION is not vec3");
  const size_t nv = xyz.size() / 3;
  for (size_t i = 0; i < nv; ++i) mesh.vertices.emplace_back(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  for (const auto& [name, accessor] : p.attributes) {
    if (name == "POSITION") continue;
    const std::vector<float> values = ReadAccessor(model, accessor, &nc, where);
    if (values.size() != nv * nc) throw UserError(where, "attribute " + name + " has the wrong count");
    if (name == "NORMAL" && nc == 3) {
      for (size_t i = 0; i < nv; ++i) mesh.vertex_normals.emplace_back(values[3 * i], values[3 * i + 1], values[3 * i + 2]);
    } else if (name == "COLOR_0" && (nc == 3 || nc == 4)) {
      for (size_t i = 0; i < nv; ++i) mesh.vertex_colors.emplace_back(values[nc * i], values[nc * i + 1], values[nc * i + 2]);
    } else if (!name.empty() && name[0] == '_' && nc == 1) {
      mesh.vertex_scalars[ScalarNameFromGltfAttribute(name)] = values;
    }
  }
  std::vector<uint32_t> indices;
  if (p.indices >= 0) {
    indices = ReadIndices(model, p.indices, where);
  } else {
    for (size_t i = 0; i < nv; ++i) indices.push_back(static_cast<uint32_t>(i));
  }
  if (indices.size() % 3) throw UserError(where, "index count is not a multiple of 3", std::to_string(indices.size()));
  for (size_t i = 0; i < indices.size(); i += 3) {
    for (int k = 0; k < 3; ++k) {
      if (indices[i + k] >= nv) throw UserError(where, "vertex index out of range", std::to_string(indices[i + k]));
    }
    mesh.faces.emplace_back(indices[i], indices[i + 1], indices[i + 2]);
  }
  return mesh;
}

}  // namespace plantnerf
