// SPDX-License-Identifier: GPL-3.0-or-later
// glTF 2.0 through Debian's libtinygltf, behind this one file.
#include "mesh/gltf_io.hpp"

#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>

#include "coseg/errors.hpp"

namespace coseg::detail {
namespace {

// Images are not needed for geometry: accept them without decoding.
bool skipImage(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) {
  return true;
}

std::string oneLine(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  for (size_t at = text.find('\n'); at != std::string::npos; at = text.find('\n', at)) text.replace(at, 1, "; ");
  return text;
}

/// Reads accessor elements as doubles, checking that they lie in their buffer.
class AccessorReader {
 public:
  AccessorReader(const tinygltf::Model& model, int index, const std::string& what, const std::string& path) {
    if (index < 0 || index >= static_cast<int>(model.accessors.size()))
      throw IoError(path + ": " + what + " refers to accessor " + std::to_string(index) + ", which does not exist");
    const tinygltf::Accessor& a = model.accessors[index];
    if (a.sparse.isSparse) throw IoError(path + ": " + what + " uses a sparse accessor, which coseg does not read");
    if (a.bufferView < 0 || a.bufferView >= static_cast<int>(model.bufferViews.size()))
      throw IoError(path + ": " + what + ": accessor " + std::to_string(index) + " has no buffer view");
    const tinygltf::BufferView& view = model.bufferViews[a.bufferView];
    if (view.buffer < 0 || view.buffer >= static_cast<int>(model.buffers.size()))
      throw IoError(path + ": " + what + ": buffer view " + std::to_string(a.bufferView) + " has no buffer");
    const std::vector<unsigned char>& buffer = model.buffers[view.buffer].data;
    componentType_ = a.componentType;
    componentSize_ = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(a.componentType));
    components_ = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type));
    const int stride = a.ByteStride(view);
    if (componentSize_ <= 0 || components_ <= 0 || stride <= 0)
      throw IoError(path + ": " + what + ": accessor " + std::to_string(index) + " has an invalid type");
    count_ = a.count;
    normalized_ = a.normalized;
    stride_ = static_cast<size_t>(stride);
    // Every element within the view and the buffer, each test made so that
    // no sum or product can wrap around.
    const size_t element = static_cast<size_t>(components_) * static_cast<size_t>(componentSize_);
    const size_t viewEnd = view.byteLength <= SIZE_MAX - view.byteOffset ? view.byteOffset + view.byteLength : SIZE_MAX;
    const size_t limit = std::min(viewEnd, buffer.size());
    const bool starts = view.byteOffset <= limit && a.byteOffset <= limit - view.byteOffset;
    const size_t room = starts ? limit - view.byteOffset - a.byteOffset : 0;
    if (!starts || (count_ > 0 && (room < element || (count_ - 1) > (room - element) / stride_)))
      throw IoError(path + ": " + what + ": accessor " + std::to_string(index) + " reaches past its buffer");
    data_ = buffer.data() + view.byteOffset + a.byteOffset;
  }
  size_t count() const { return count_; }
  int components() const { return components_; }
  double operator()(size_t element, int component) const {
    const unsigned char* p = data_ + element * stride_ + component * componentSize_;
    switch (componentType_) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: return load<float>(p, 0);
      case TINYGLTF_COMPONENT_TYPE_DOUBLE: return load<double>(p, 0);
      case TINYGLTF_COMPONENT_TYPE_BYTE: return load<int8_t>(p, 127.0);
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return load<uint8_t>(p, 255.0);
      case TINYGLTF_COMPONENT_TYPE_SHORT: return load<int16_t>(p, 32767.0);
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return load<uint16_t>(p, 65535.0);
      case TINYGLTF_COMPONENT_TYPE_INT: return load<int32_t>(p, 0);
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return load<uint32_t>(p, 0);
    }
    return 0;
  }

 private:
  /// A value of type T; integers scaled to [-1, 1] or [0, 1] when the
  /// accessor is normalized (KHR_mesh_quantization).
  template <typename T>
  double load(const unsigned char* p, double normalizer) const {
    T v;
    std::memcpy(&v, p, sizeof v);
    const double x = static_cast<double>(v);
    return normalized_ && normalizer > 0 ? std::max(x / normalizer, -1.0) : x;
  }
  const unsigned char* data_ = nullptr;
  size_t count_ = 0, stride_ = 0;
  int componentType_ = 0, componentSize_ = 0, components_ = 0;
  bool normalized_ = false;
};

Eigen::Affine3d nodeTransform(const tinygltf::Node& node) {
  Eigen::Affine3d t = Eigen::Affine3d::Identity();
  if (node.matrix.size() == 16) {
    Eigen::Matrix4d m;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m(r, c) = node.matrix[4 * c + r];  // column-major
    t.matrix() = m;
    return t;
  }
  if (node.translation.size() == 3) t.translate(Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]));
  if (node.rotation.size() == 4)  // x, y, z, w
    t.rotate(Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]).normalized());
  if (node.scale.size() == 3) t.scale(Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]));
  return t;
}

/// What a scene may place: nodes shared by several parents place their
/// meshes once per path from the scene, so a file of a few hundred bytes can
/// ask for billions of nodes or vertices.
struct SceneBudget {
  /// Node placements left (100,000 in all).
  long long nodes = 100000;
  /// Nesting depth left: addNode recurses once per level.
  int depth = 1000;
  /// Vertices left: every vertex the file's buffers can hold (3 bytes each
  /// at the least) plus 5,000,000 placed by instancing.
  size_t vertices = 0;
};

/// Appends the triangles of one primitive, placed by `world`.
void addPrimitive(const tinygltf::Model& model, const tinygltf::Primitive& primitive, const Eigen::Affine3d& world,
                  const std::string& where, const std::string& path, TriangleSoup& soup, SceneBudget& budget) {
  const int mode = primitive.mode < 0 ? TINYGLTF_MODE_TRIANGLES : primitive.mode;
  if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN)
    return;  // points and lines have no faces
  const auto position = primitive.attributes.find("POSITION");
  if (position == primitive.attributes.end()) throw IoError(path + ": " + where + " has no POSITION attribute");
  const AccessorReader xyz(model, position->second, where + " POSITION", path);
  if (xyz.components() != 3) throw IoError(path + ": " + where + " POSITION is not a 3-vector");
  if (xyz.count() > budget.vertices)
    throw IoError(path + ": the scene places too many vertices (nodes that instance its meshes many times over)");
  budget.vertices -= xyz.count();
  const int first = static_cast<int>(soup.xyz.size() / 3);
  for (size_t v = 0; v < xyz.count(); ++v) {
    const Eigen::Vector3d p = world * Eigen::Vector3d(xyz(v, 0), xyz(v, 1), xyz(v, 2));
    soup.xyz.insert(soup.xyz.end(), {p.x(), p.y(), p.z()});
  }
  std::vector<long long> corner;
  if (primitive.indices >= 0) {
    const AccessorReader indices(model, primitive.indices, where + " indices", path);
    for (size_t i = 0; i < indices.count(); ++i) {
      const double index = indices(i, 0);
      if (!(index >= 0 && index < static_cast<double>(xyz.count())))
        throw IoError(path + ": " + where + " index " + std::to_string(i) + " refers to vertex " +
                      (std::abs(index) < 9e18 ? std::to_string(static_cast<long long>(index)) : std::to_string(index)) +
                      ", but there are " + std::to_string(xyz.count()));
      corner.push_back(static_cast<long long>(index));
    }
  } else {
    for (size_t v = 0; v < xyz.count(); ++v) corner.push_back(static_cast<long long>(v));
  }
  const bool mirrored = world.linear().determinant() < 0;
  auto addTriangle = [&](long long a, long long b, long long c) {
    if (mirrored) std::swap(b, c);
    soup.triangles.insert(soup.triangles.end(), {first + static_cast<int>(a), first + static_cast<int>(b), first + static_cast<int>(c)});
  };
  const size_t n = corner.size();
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    for (size_t i = 0; i + 2 < n; i += 3) addTriangle(corner[i], corner[i + 1], corner[i + 2]);
  } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
    for (size_t i = 0; i + 2 < n; ++i)
      i % 2 == 0 ? addTriangle(corner[i], corner[i + 1], corner[i + 2]) : addTriangle(corner[i + 1], corner[i], corner[i + 2]);
  } else {
    for (size_t i = 1; i + 1 < n; ++i) addTriangle(corner[0], corner[i], corner[i + 1]);
  }
}

void addNode(const tinygltf::Model& model, int index, const Eigen::Affine3d& parent, std::vector<bool>& onPath,
             const std::string& path, TriangleSoup& soup, SceneBudget& budget) {
  if (index < 0 || index >= static_cast<int>(model.nodes.size()))
    throw IoError(path + ": the scene refers to node " + std::to_string(index) + ", which does not exist");
  if (onPath[index]) throw IoError(path + ": node " + std::to_string(index) + " is its own ancestor");
  if (--budget.nodes < 0)
    throw IoError(path + ": the scene places more than 100000 nodes (nodes shared by many parents)");
  if (--budget.depth < 0) throw IoError(path + ": nodes nested more than 1000 deep");
  onPath[index] = true;
  const tinygltf::Node& node = model.nodes[index];
  const Eigen::Affine3d world = parent * nodeTransform(node);
  if (node.mesh >= 0) {
    if (node.mesh >= static_cast<int>(model.meshes.size()))
      throw IoError(path + ": node " + std::to_string(index) + " refers to mesh " + std::to_string(node.mesh) +
                    ", which does not exist");
    const auto& primitives = model.meshes[node.mesh].primitives;
    for (size_t p = 0; p < primitives.size(); ++p)
      addPrimitive(model, primitives[p], world,
                   "mesh " + std::to_string(node.mesh) + " primitive " + std::to_string(p), path, soup, budget);
  }
  for (int child : node.children) addNode(model, child, world, onPath, path, soup, budget);
  onPath[index] = false;
  ++budget.depth;
}

}  // namespace

namespace {

// Parsing from memory reads no file: a buffer or image that is not a data:
// URI (or, in a .glb, the BIN chunk) is reported as missing.
bool noFileExists(const std::string&, void*) { return false; }
std::string sameFilePath(const std::string& path, void*) { return path; }
bool noFileRead(std::vector<unsigned char>*, std::string* error, const std::string& path, void*) {
  if (error) *error += "external file '" + path + "' is not read when parsing from memory\n";
  return false;
}
bool noFileWrite(std::string* error, const std::string&, const std::vector<unsigned char>&, void*) {
  if (error) *error += "writing is not supported\n";
  return false;
}

/// tinygltf 2.7.0 checks that a .glb's BIN chunk fits without counting the
/// chunk's 8-byte header, then copies up to 8 bytes past the data (found by
/// fuzz_glb, ASan heap-buffer-overflow): the chunk is checked here first.
void checkGlbChunks(const std::string& data, const std::string& path) {
  if (data.size() < 20) return;  // tinygltf refuses it
  uint32_t length = 0, jsonLength = 0, binLength = 0;
  std::memcpy(&length, data.data() + 8, 4);
  std::memcpy(&jsonLength, data.data() + 12, 4);
  const uint64_t end = std::min<uint64_t>(length, data.size());
  const uint64_t bin = 20ull + jsonLength;  // where the BIN chunk's header starts
  if (bin + 8 > end) return;                // no BIN chunk, or one tinygltf refuses
  std::memcpy(&binLength, data.data() + bin, 4);
  if (bin + 8 + binLength > end)
    throw IoError(path + ": not a readable glTF 2.0 file: its BIN chunk reaches past the end of the data");
}

/// Loads a .glb from its bytes; `folder` is where files it names are found.
bool loadGlb(tinygltf::TinyGLTF& loader, tinygltf::Model& model, std::string& error, std::string& warning,
             const std::string& data, const std::string& folder, const std::string& path) {
  if (data.size() > std::numeric_limits<unsigned int>::max()) throw IoError(path + ": glTF data too large");
  checkGlbChunks(data, path);
  return loader.LoadBinaryFromMemory(&model, &error, &warning, reinterpret_cast<const unsigned char*>(data.data()),
                                     static_cast<unsigned int>(data.size()), folder);
}

/// The triangles of a loaded model's default scene.
TriangleSoup sceneTriangles(const tinygltf::Model& model, const std::string& path) {
  for (const std::string& required : model.extensionsRequired)
    if (required == "KHR_draco_mesh_compression" || required == "EXT_meshopt_compression")
      throw IoError(path + ": its meshes are compressed (" + required + "), which coseg does not read");
  if (model.scenes.empty()) throw IoError(path + ": the glTF file has no scene");
  const int scene = model.defaultScene >= 0 && model.defaultScene < static_cast<int>(model.scenes.size()) ? model.defaultScene : 0;
  TriangleSoup soup;
  std::vector<bool> onPath(model.nodes.size(), false);
  SceneBudget budget;
  budget.vertices = 5000000;
  for (const tinygltf::Buffer& buffer : model.buffers) budget.vertices += buffer.data.size() / 3;
  for (int node : model.scenes[scene].nodes)
    addNode(model, node, Eigen::Affine3d::Identity(), onPath, path, soup, budget);
  if (soup.triangles.empty())
    throw IoError(path + ": scene " + std::to_string(scene) + " has no triangle (no mesh, or only points and lines)");
  return soup;
}

}  // namespace

TriangleSoup readGltf(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw IoError(path + ": no such file");
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(skipImage, nullptr);
  tinygltf::Model model;
  std::string error, warning;
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  bool ok = false;
  if (ext == ".glb") {
    // Read here, not by LoadBinaryFromFile, so that the chunks are checked
    // first (and an empty file is an error, where tinygltf threw out_of_range).
    std::ifstream in(path, std::ios::binary);
    const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in && !in.eof()) throw IoError(path + ": read error");
    ok = loadGlb(loader, model, error, warning, data, std::filesystem::path(path).parent_path().string(), path);
  } else {
    ok = loader.LoadASCIIFromFile(&model, &error, &warning, path);
  }
  if (!ok) throw IoError(path + ": not a readable glTF 2.0 file: " + oneLine(error.empty() ? "unknown error" : error));
  return sceneTriangles(model, path);
}

TriangleSoup parseGltf(const std::string& data, bool binary, const std::string& source) {
  if (data.size() > std::numeric_limits<unsigned int>::max()) throw IoError(source + ": glTF data too large");
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(skipImage, nullptr);
  loader.SetFsCallbacks({noFileExists, sameFilePath, noFileRead, noFileWrite, nullptr});
  tinygltf::Model model;
  std::string error, warning;
  const bool ok = binary ? loadGlb(loader, model, error, warning, data, "", source)
                         : loader.LoadASCIIFromString(&model, &error, &warning, data.data(),
                                                      static_cast<unsigned int>(data.size()), "");
  if (!ok) throw IoError(source + ": not a readable glTF 2.0 file: " + oneLine(error.empty() ? "unknown error" : error));
  return sceneTriangles(model, source);
}

}  // namespace coseg::detail
