// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// glTF 2.0 files written by hand (not with the library under test): one
// buffer of accessors, and the scene JSON given as text by the test.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace coseg::testing {

class GltfFile {
 public:
  /// Adds a VEC3 float accessor of positions; returns its index.
  int addPositions(const std::vector<float>& xyz) {
    float lo[3] = {xyz[0], xyz[1], xyz[2]}, hi[3] = {xyz[0], xyz[1], xyz[2]};
    for (size_t i = 0; i < xyz.size(); ++i) {
      lo[i % 3] = std::min(lo[i % 3], xyz[i]);
      hi[i % 3] = std::max(hi[i % 3], xyz[i]);
    }
    const std::string bounds = ",\"min\":[" + num(lo[0]) + "," + num(lo[1]) + "," + num(lo[2]) + "],\"max\":[" +
                               num(hi[0]) + "," + num(hi[1]) + "," + num(hi[2]) + "]";
    return addAccessor(xyz.data(), xyz.size() * 4, xyz.size() / 3, 5126, "VEC3", bounds, 34962);
  }
  /// Adds a SCALAR unsigned-int accessor of indices; returns its index.
  int addIndices(const std::vector<uint32_t>& indices) {
    return addAccessor(indices.data(), indices.size() * 4, indices.size(), 5125, "SCALAR", "", 34963);
  }
  /// The whole JSON document; `scene` holds the "scene", "scenes", "nodes"
  /// and "meshes" members (text, without braces).
  std::string json(const std::string& scene, const std::string& bufferUri) const {
    std::string views, accessors;
    for (size_t i = 0; i < views_.size(); ++i) {
      views += (i ? "," : "") + views_[i];
      accessors += (i ? "," : "") + accessors_[i];
    }
    return "{\"asset\":{\"version\":\"2.0\"}," + scene + ",\"buffers\":[{" + bufferUri +
           "\"byteLength\":" + std::to_string(bin_.size()) + "}],\"bufferViews\":[" + views + "],\"accessors\":[" +
           accessors + "]}";
  }
  /// A .gltf with its buffer inline as a base64 data URI.
  void writeGltf(const std::string& path, const std::string& scene) const {
    std::ofstream(path, std::ios::binary) << json(scene, "\"uri\":\"data:application/octet-stream;base64," + base64(bin_) + "\",");
  }
  /// A .gltf whose buffer is the file `binName` beside it (written too unless `writeBin` is false).
  void writeGltfWithBin(const std::string& path, const std::string& binName, const std::string& scene,
                        bool writeBin = true) const {
    std::ofstream(path, std::ios::binary) << json(scene, "\"uri\":\"" + binName + "\",");
    if (writeBin) {
      const std::string dir = path.substr(0, path.find_last_of('/') + 1);
      std::ofstream(dir + binName, std::ios::binary).write(bin_.data(), static_cast<std::streamsize>(bin_.size()));
    }
  }
  /// A .glb: header, JSON chunk, BIN chunk.
  void writeGlb(const std::string& path, const std::string& scene) const { writeGlbJson(path, json(scene, "")); }
  /// A .glb of the JSON document `text` (json(scene, ""), edited) and the buffer.
  void writeGlbJson(const std::string& path, std::string text) const {
    while (text.size() % 4) text += ' ';
    std::string bin = bin_;
    while (bin.size() % 4) bin += '\0';
    std::string out;
    put(out, 0x46546C67u);  // "glTF"
    put(out, 2u);
    put(out, static_cast<uint32_t>(12 + 8 + text.size() + 8 + bin.size()));
    put(out, static_cast<uint32_t>(text.size()));
    put(out, 0x4E4F534Au);  // "JSON"
    out += text;
    put(out, static_cast<uint32_t>(bin.size()));
    put(out, 0x004E4942u);  // "BIN"
    out += bin;
    std::ofstream(path, std::ios::binary).write(out.data(), static_cast<std::streamsize>(out.size()));
  }

 private:
  int addAccessor(const void* data, size_t bytes, size_t count, int componentType, const std::string& type,
                  const std::string& bounds, int target) {
    while (bin_.size() % 4) bin_ += '\0';
    const size_t offset = bin_.size();
    bin_.append(static_cast<const char*>(data), bytes);
    const int index = static_cast<int>(views_.size());
    views_.push_back("{\"buffer\":0,\"byteOffset\":" + std::to_string(offset) + ",\"byteLength\":" + std::to_string(bytes) +
                     ",\"target\":" + std::to_string(target) + "}");
    accessors_.push_back("{\"bufferView\":" + std::to_string(index) + ",\"componentType\":" +
                         std::to_string(componentType) + ",\"count\":" + std::to_string(count) + ",\"type\":\"" + type +
                         "\"" + bounds + "}");
    return index;
  }
  static std::string num(float v) { return std::to_string(v); }
  static void put(std::string& out, uint32_t v) {
    char b[4];
    std::memcpy(b, &v, 4);
    out.append(b, 4);
  }
  static std::string base64(const std::string& in) {
    static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (size_t i = 0; i < in.size(); i += 3) {
      const uint32_t b = (static_cast<unsigned char>(in[i]) << 16) |
                         (i + 1 < in.size() ? static_cast<unsigned char>(in[i + 1]) << 8 : 0) |
                         (i + 2 < in.size() ? static_cast<unsigned char>(in[i + 2]) : 0);
      out += table[(b >> 18) & 63];
      out += table[(b >> 12) & 63];
      out += i + 1 < in.size() ? table[(b >> 6) & 63] : '=';
      out += i + 2 < in.size() ? table[b & 63] : '=';
    }
    return out;
  }
  std::string bin_;
  std::vector<std::string> views_, accessors_;
};

}  // namespace coseg::testing
