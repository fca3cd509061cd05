// SPDX-License-Identifier: GPL-3.0-or-later
#include "label/family.hpp"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "coseg/errors.hpp"
#include "coseg/labels.hpp"
#include "coseg/mesh.hpp"

namespace coseg::label {
namespace fs = std::filesystem;

namespace {

bool isFile(const fs::path& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

template <typename T>
void put(std::string& bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  bytes.append(raw, sizeof(T));
}

/// A part name a label file can hold: one line, not blank, no edge spaces.
void checkPartName(const std::string& name) {
  if (name.empty() || name.find_first_of("\r\n") != std::string::npos || name.front() == ' ' || name.back() == ' ' ||
      name.find_first_not_of(" \t") == std::string::npos)
    throw InvalidInput(fmt::format("part name '{}' must be one non-blank line without leading or trailing spaces", name));
}

/// Per line, one number in [0, 1]; an unreadable line gives 0.
Eigen::VectorXf readConfidence(const fs::path& path, int faces) {
  std::istringstream in(readFile(path.string()));
  Eigen::VectorXf c(faces);
  std::string line;
  int i = 0;
  for (; i < faces && std::getline(in, line); ++i) {
    char* end = nullptr;
    const float v = std::strtof(line.c_str(), &end);
    c[i] = end == line.c_str() ? 0.f : std::clamp(v, 0.f, 1.f);
  }
  if (i != faces) throw IoError(fmt::format("{}: {} confidences for a mesh of {} faces", path.string(), i, faces));
  return c;
}

/// The part names a run wrote to `out`/coseg.json ("part_names"); none
/// where it is absent or not one of ours.
std::vector<std::string> runPartNames(const std::string& out) {
  const fs::path record = fs::path(out) / "coseg.json";
  if (!isFile(record)) return {};
  try {
    const nlohmann::json j = nlohmann::json::parse(readFile(record.string()));
    if (j.contains("part_names") && j["part_names"].is_array()) return j["part_names"].get<std::vector<std::string>>();
  } catch (const std::exception&) {
  }
  return {};
}

}  // namespace

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot be read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> paletteHex() {
  std::vector<std::string> out;
  for (int l = 0; l < 12; ++l) {
    const auto c = labelColor(l);
    out.push_back(fmt::format("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]));
  }
  return out;
}

Family::Family(const std::string& family, const std::string& out) : out_(out) {
  addMeshFiles(inputs_, family);
  checkRunInputs(inputs_);
  std::error_code ec;
  if (fs::exists(out_, ec) && !fs::is_directory(out_, ec)) throw IoError(out_ + ": is not a folder (-o OUT)");
  strokes_.resize(inputs_.meshes.size());
  outputs_.resize(inputs_.meshes.size());
  for (std::size_t i = 0; i < strokes_.size(); ++i)
    strokes_[i] = Eigen::VectorXi::Constant(inputs_.meshes[i].inputFaceCount, -1);
  loadParts();
  loadStrokes();
  loadOutputs();
  // With no parts named anywhere, the last run's labels give them.
  if (parts_.empty()) {
    int most = -1;
    for (const ShapeLabels& o : outputs_)
      if (o.labels.size() > 0) most = std::max(most, o.labels.maxCoeff());
    for (int p = 0; p <= most; ++p) parts_.push_back(fmt::format("part{}", p));
  }
}

std::string Family::strokesDir() const { return (fs::path(out_) / "strokes").string(); }

void Family::loadParts() {
  const fs::path file = fs::path(strokesDir()) / "parts.json";
  if (isFile(file)) {
    try {
      parts_ = nlohmann::json::parse(readFile(file.string())).at("parts").get<std::vector<std::string>>();
      for (const std::string& p : parts_) checkPartName(p);
    } catch (const std::exception& e) {
      throw IoError(fmt::format("{}: not a list of parts ({})", file.string(), e.what()));
    }
    return;
  }
  parts_ = runPartNames(out_);
}

void Family::loadStrokes() {
  for (int i = 0; i < size(); ++i) {
    const fs::path file = fs::path(strokesDir()) / (inputs_.names[i] + "_labels.txt");
    if (!isFile(file)) continue;
    std::vector<std::string> vocabulary;
    const FaceLabels read = readLabeledWithVocabulary(file.string(), inputs_.meshes[i].inputFaceCount, vocabulary);
    std::vector<int> id(vocabulary.size());
    for (std::size_t v = 0; v < vocabulary.size(); ++v) {
      const auto at = std::find(parts_.begin(), parts_.end(), vocabulary[v]);
      id[v] = static_cast<int>(at - parts_.begin());
      if (at == parts_.end()) parts_.push_back(vocabulary[v]);
    }
    for (Eigen::Index f = 0; f < read.label.size(); ++f) strokes_[i][f] = read.label[f] < 0 ? -1 : id[read.label[f]];
  }
}

void Family::loadOutputs() {
  // A guided run's labels are its parts (coseg.json "part_names"): shown
  // as the parts of those names now, and free where a part is gone.
  std::vector<int> toPart;
  for (const std::string& name : runPartNames(out_)) {
    const auto at = std::find(parts_.begin(), parts_.end(), name);
    toPart.push_back(at == parts_.end() ? -1 : static_cast<int>(at - parts_.begin()));
  }
  for (int i = 0; i < size(); ++i) {
    const int faces = inputs_.meshes[i].inputFaceCount;
    const fs::path seg = fs::path(out_) / (inputs_.names[i] + ".seg");
    const fs::path conf = fs::path(out_) / (inputs_.names[i] + ".conf");
    outputs_[i] = {};
    if (isFile(seg)) outputs_[i].labels = readLabels(seg.string(), LabelFormat::Psb, faces).label;
    if (isFile(conf)) outputs_[i].confidence = readConfidence(conf, faces);
    for (Eigen::Index f = 0; f < outputs_[i].labels.size(); ++f) {
      int& l = outputs_[i].labels[f];
      if (!toPart.empty()) l = l < static_cast<int>(toPart.size()) ? toPart[l] : -1;
    }
  }
}

void Family::reloadOutputs() {
  std::lock_guard lock(mutex_);
  loadOutputs();
  ++version_;
}

int Family::version() {
  std::lock_guard lock(mutex_);
  return version_;
}

nlohmann::json Family::familyJson() {
  std::lock_guard lock(mutex_);
  const std::vector<std::string> palette = paletteHex();
  nlohmann::json shapes = nlohmann::json::array(), parts = nlohmann::json::array();
  for (int i = 0; i < size(); ++i) {
    const Mesh& m = inputs_.meshes[i];
    shapes.push_back({{"index", i},
                      {"id", inputs_.names[i]},
                      {"file", fs::path(inputs_.files[i]).filename().string()},
                      {"faces", m.inputFaceCount},
                      {"triangles", m.triangleCount()},
                      {"painted", (strokes_[i].array() >= 0).count()},
                      {"labeled", outputs_[i].labels.size() > 0}});
  }
  for (std::size_t p = 0; p < parts_.size(); ++p) parts.push_back({{"name", parts_[p]}, {"color", palette[p % palette.size()]}});
  return {{"title", fs::path(inputs_.files.front()).parent_path().filename().string()},
          {"shapes", shapes},
          {"parts", parts},
          {"palette", palette},
          {"version", version_}};
}

std::string Family::meshBytes(int shape) const {
  const Mesh& m = inputs_.meshes[shape];
  std::string b;
  b.reserve(12 + 12 * m.vertexCount() + 16 * m.triangleCount());
  put<std::uint32_t>(b, m.vertexCount());
  put<std::uint32_t>(b, m.triangleCount());
  put<std::uint32_t>(b, m.inputFaceCount);
  // In the unit frame loading puts meshes in (centred and scaled).
  for (int v = 0; v < m.vertexCount(); ++v)
    for (int c = 0; c < 3; ++c) put<float>(b, static_cast<float>(m.V(v, c)));
  for (int t = 0; t < m.triangleCount(); ++t)
    for (int c = 0; c < 3; ++c) put<std::uint32_t>(b, m.F(t, c));
  for (int t = 0; t < m.triangleCount(); ++t) put<std::uint32_t>(b, m.inputFace[t]);
  return b;
}

std::string Family::strokeBytes(int shape) {
  std::lock_guard lock(mutex_);
  std::string b;
  for (Eigen::Index f = 0; f < strokes_[shape].size(); ++f) put<std::int32_t>(b, strokes_[shape][f]);
  return b;
}

std::string Family::labelBytes(int shape) {
  std::lock_guard lock(mutex_);
  const ShapeLabels& o = outputs_[shape];
  const int faces = inputs_.meshes[shape].inputFaceCount;
  std::string b;
  put<std::uint32_t>(b, faces);
  put<std::uint32_t>(b, o.labels.size() > 0);
  put<std::uint32_t>(b, o.confidence.size() > 0);
  for (int f = 0; f < faces; ++f) put<std::int32_t>(b, o.labels.size() > 0 ? o.labels[f] : -1);
  for (Eigen::Index f = 0; f < o.confidence.size(); ++f) put<float>(b, o.confidence[f]);
  return b;
}

int Family::setStrokes(int shape, const std::string& bytes) {
  std::lock_guard lock(mutex_);
  const int faces = inputs_.meshes[shape].inputFaceCount;
  if (bytes.size() != static_cast<std::size_t>(faces) * 4)
    throw InvalidInput(fmt::format("strokes of {}: {} bytes for {} faces (want 4 a face)", inputs_.names[shape],
                                   bytes.size(), faces));
  Eigen::VectorXi s(faces);
  const int parts = static_cast<int>(parts_.size());
  for (int f = 0; f < faces; ++f) {
    std::int32_t v;
    std::memcpy(&v, bytes.data() + 4 * f, 4);
    if (v < -1 || v >= parts)
      throw InvalidInput(fmt::format("strokes of {}: face {} has part {}, outside -1..{}", inputs_.names[shape], f, v,
                                     parts - 1));
    s[f] = v;
  }
  strokes_[shape] = s;
  writeStrokes(shape);
  return ++version_;
}

void Family::writeStrokes(int shape) {
  const fs::path dir = strokesDir();
  const fs::path file = dir / (inputs_.names[shape] + "_labels.txt");
  const Eigen::VectorXi& s = strokes_[shape];
  if ((s.array() < 0).all()) {
    std::error_code ec;
    fs::remove(file, ec);
    return;
  }
  // Every part up to the last one painted here, in the parts' order, so
  // that the labels' vocabulary (first met) keeps the page's ids.
  std::string text;
  char buf[16];
  for (int p = 0; p <= s.maxCoeff(); ++p) {
    text += parts_[p] + "\n";
    bool first = true;
    for (Eigen::Index f = 0; f < s.size(); ++f) {
      if (s[f] != p) continue;
      if (!first) text.push_back(' ');
      first = false;
      const auto r = std::to_chars(buf, buf + sizeof buf, f + 1);
      text.append(buf, r.ptr);
    }
    text += "\n";
  }
  fs::create_directories(dir);
  writeFileAtomically(file.string(), text);
}

void Family::writeParts() {
  fs::create_directories(strokesDir());
  writeFileAtomically((fs::path(strokesDir()) / "parts.json").string(), nlohmann::json({{"parts", parts_}}).dump(1) + "\n");
}

void Family::setParts(const std::vector<std::string>& parts, const std::vector<int>& from) {
  std::lock_guard lock(mutex_);
  if (from.size() != parts.size())
    throw InvalidInput(fmt::format("parts: {} names but {} entries in 'from'", parts.size(), from.size()));
  std::vector<int> to(parts_.size(), -1);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    checkPartName(parts[i]);
    if (std::count(parts.begin(), parts.end(), parts[i]) > 1)
      throw InvalidInput(fmt::format("parts: '{}' is named twice", parts[i]));
    if (from[i] < -1 || from[i] >= static_cast<int>(parts_.size()) || (from[i] >= 0 && to[from[i]] >= 0))
      throw InvalidInput(fmt::format("parts: 'from' entry {} is not an unused old part id", from[i]));
    if (from[i] >= 0) to[from[i]] = static_cast<int>(i);
  }
  parts_ = parts;
  writeParts();
  for (int i = 0; i < size(); ++i) {
    bool changed = false;
    for (Eigen::Index f = 0; f < strokes_[i].size(); ++f) {
      const int old = strokes_[i][f];
      if (old < 0) continue;
      strokes_[i][f] = to[old];
      changed |= to[old] != old;
    }
    if (changed) writeStrokes(i);
    for (Eigen::Index f = 0; f < outputs_[i].labels.size(); ++f) {
      int& l = outputs_[i].labels[f];
      if (l >= 0) l = l < static_cast<int>(to.size()) ? to[l] : -1;
    }
  }
  ++version_;
}

std::vector<std::string> Family::parts() {
  std::lock_guard lock(mutex_);
  return parts_;
}

bool Family::readyToRun(std::string& problem) {
  std::lock_guard lock(mutex_);
  std::vector<bool> used(parts_.size(), false);
  for (const Eigen::VectorXi& s : strokes_)
    for (Eigen::Index f = 0; f < s.size(); ++f)
      if (s[f] >= 0) used[s[f]] = true;
  if (std::none_of(used.begin(), used.end(), [](bool u) { return u; })) {
    problem = "no face is painted: paint a few strokes of each part first";
    return false;
  }
  for (std::size_t p = 0; p < used.size(); ++p)
    if (!used[p]) {
      problem = fmt::format("part '{}' has no painted face: paint it on some shape or delete it", parts_[p]);
      return false;
    }
  return true;
}

}  // namespace coseg::label
