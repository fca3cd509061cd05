// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/labels.hpp"

#include <algorithm>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "coseg/errors.hpp"

namespace coseg {
namespace {

std::string materialName(int label) { return label < 0 ? "unlabeled" : "part" + std::to_string(label); }

std::string shortestDouble(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string readText(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw IoError(path + ": no such file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  std::string s = ss.str();
  if (s.find('\0') != std::string::npos) throw IoError(path + ": not a text label file (contains binary data)");
  return s;
}

std::vector<std::string> splitLines(const std::string& s) {
  std::vector<std::string> lines;
  std::istringstream in(s);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

bool isBlank(const std::string& s) { return s.find_first_not_of(" \t") == std::string::npos; }

std::string trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

FaceLabels readLabeledImpl(const std::string& path, int faceCount, std::vector<std::string>* vocabulary) {
  const std::vector<std::string> lines = splitLines(readText(path));
  FaceLabels out;
  out.label = Eigen::VectorXi::Constant(faceCount, -1);
  std::vector<std::string> localVocabulary;
  std::vector<std::string>& vocab = vocabulary ? *vocabulary : localVocabulary;
  size_t i = 0;
  int parts = 0;
  while (i < lines.size()) {
    if (isBlank(lines[i])) { ++i; continue; }
    const std::string name = trim(lines[i]);
    const size_t nameLine = i + 1;
    ++i;
    if (i >= lines.size()) throw IoError(path + ": line " + std::to_string(nameLine) + ": part '" + name + "' has no face list");
    int label = -1;
    for (size_t k = 0; k < vocab.size(); ++k)
      if (vocab[k] == name) label = static_cast<int>(k);
    if (label < 0) {
      label = static_cast<int>(vocab.size());
      vocab.push_back(name);
    }
    std::istringstream faces(lines[i]);
    std::string tok;
    while (faces >> tok) {
      long long f = 0;
      auto r = std::from_chars(tok.data(), tok.data() + tok.size(), f);
      if (r.ec != std::errc() || r.ptr != tok.data() + tok.size())
        throw IoError(path + ": line " + std::to_string(i + 1) + ": '" + tok + "' is not a face index (is this a labels file?)");
      if (f < 1 || f > faceCount)
        throw IoError(path + ": line " + std::to_string(i + 1) + ": face " + std::to_string(f) + " out of range 1.." +
                      std::to_string(faceCount) + " (does the mesh match?)");
      if (out.label[f - 1] >= 0 && out.label[f - 1] != label)
        throw IoError(path + ": line " + std::to_string(i + 1) + ": face " + std::to_string(f) + " is listed under two parts");
      out.label[f - 1] = label;
    }
    ++i;
    ++parts;
  }
  if (parts == 0) throw IoError(path + ": no parts in the labels file");
  out.partNames = vocab;
  return out;
}

FaceLabels readSegImpl(const std::string& path, int faceCount, int base, bool allowFree = false) {
  const std::vector<std::string> lines = splitLines(readText(path));
  FaceLabels out;
  std::vector<int> values;
  values.reserve(faceCount);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (isBlank(lines[i])) continue;
    const std::string t = trim(lines[i]);
    long long v = 0;
    auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size())
      throw IoError(path + ": line " + std::to_string(i + 1) + ": '" + t + "' is not a label");
    if (allowFree && v == base - 1) {  // a free face: -1 in a 0-based file, 0 in a 1-based one
      values.push_back(-1);
      continue;
    }
    if (v < base)
      throw IoError(path + ": line " + std::to_string(i + 1) + ": label " + std::to_string(v) + " below " +
                    std::to_string(base) + " (" + (base ? "COSEG labels are 1-based" : "labels are 0-based") + ")");
    values.push_back(static_cast<int>(v - base));
  }
  if (static_cast<int>(values.size()) != faceCount)
    throw IoError(path + ": has " + std::to_string(values.size()) + " labels, the mesh has " + std::to_string(faceCount) + " faces");
  out.label = Eigen::Map<Eigen::VectorXi>(values.data(), faceCount);
  return out;
}

}  // namespace

FaceLabels readLabels(const std::string& path, LabelFormat format, int faceCount) {
  switch (format) {
    case LabelFormat::Labeled: return readLabeledImpl(path, faceCount, nullptr);
    case LabelFormat::Psb: return readSegImpl(path, faceCount, 0);
    case LabelFormat::Coseg: return readSegImpl(path, faceCount, 1);
  }
  throw InvalidInput(path + ": unknown label format");
}

FaceLabels readPartialLabels(const std::string& path, LabelFormat format, int faceCount,
                             std::vector<std::string>* vocabulary) {
  switch (format) {
    case LabelFormat::Labeled: return readLabeledImpl(path, faceCount, vocabulary);
    case LabelFormat::Psb: return readSegImpl(path, faceCount, 0, true);
    case LabelFormat::Coseg: return readSegImpl(path, faceCount, 1, true);
  }
  throw InvalidInput(path + ": unknown label format");
}

FaceLabels readLabeledWithVocabulary(const std::string& path, int faceCount, std::vector<std::string>& vocabulary) {
  return readLabeledImpl(path, faceCount, &vocabulary);
}

LabelFormat detectLabelFormat(const std::string& path) {
  const std::string name = std::filesystem::path(path).filename().string();
  if (name.size() >= 11 && name.compare(name.size() - 11, 11, "_labels.txt") == 0) return LabelFormat::Labeled;
  const std::string text = readText(path);
  std::istringstream in(text);
  std::string tok;
  bool any = false;
  while (in >> tok) {
    any = true;
    if (tok == "0") return LabelFormat::Psb;
    if (tok.find_first_not_of("0123456789-+") != std::string::npos) return LabelFormat::Labeled;
  }
  if (!any) throw IoError(path + ": empty label file");
  return LabelFormat::Coseg;
}

std::vector<Eigen::VectorXi> readHumanSegmentations(const std::string& dir, const std::string& id, int faceCount) {
  namespace fs = std::filesystem;
  const fs::path folder = fs::path(dir) / id;
  const std::string pattern = (folder / (id + "_<n>.seg")).string();
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw IoError(pattern + ": no human segmentation of shape '" + id + "' (no folder " + folder.string() + ")");
  // <id>_<n>.seg with n a number, in ascending n.
  std::vector<std::pair<long long, fs::path>> files;
  const std::string prefix = id + "_";
  for (const fs::directory_entry& entry : fs::directory_iterator(folder)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_regular_file() || name.size() <= prefix.size() + 4 || name.compare(0, prefix.size(), prefix) != 0 ||
        name.compare(name.size() - 4, 4, ".seg") != 0)
      continue;
    const std::string n = name.substr(prefix.size(), name.size() - prefix.size() - 4);
    long long value = 0;
    const auto r = std::from_chars(n.data(), n.data() + n.size(), value);
    if (r.ec == std::errc() && r.ptr == n.data() + n.size()) files.emplace_back(value, entry.path());
  }
  if (files.empty()) throw IoError(pattern + ": no human segmentation of shape '" + id + "' in " + folder.string());
  std::sort(files.begin(), files.end());
  std::vector<Eigen::VectorXi> segmentations;
  for (const auto& file : files) segmentations.push_back(readLabels(file.second.string(), LabelFormat::Psb, faceCount).label);
  return segmentations;
}

Eigen::VectorXi connectedPieces(const Mesh& mesh, const DualGraph& graph, const Eigen::VectorXi& inputFaceLabels) {
  if (graph.nodeCount() != mesh.triangleCount())
    throw InvalidInput("connectedPieces: the dual graph has " + std::to_string(graph.nodeCount()) + " nodes, mesh '" +
                       mesh.source + "' has " + std::to_string(mesh.triangleCount()) + " triangles");
  const Eigen::VectorXi label = toTriangles(mesh, inputFaceLabels);  // validates the size
  const int nt = mesh.triangleCount();
  Eigen::VectorXi piece = Eigen::VectorXi::Constant(nt, -1);
  std::vector<int> stack;
  int pieces = 0;
  for (int seed = 0; seed < nt; ++seed) {
    if (piece[seed] >= 0) continue;
    piece[seed] = pieces;
    stack.assign(1, seed);
    while (!stack.empty()) {
      const int t = stack.back();
      stack.pop_back();
      for (int k = graph.offset[t]; k < graph.offset[t + 1]; ++k) {
        const int u = graph.neighbor[k];
        if (piece[u] < 0 && label[u] == label[t]) {
          piece[u] = pieces;
          stack.push_back(u);
        }
      }
    }
    ++pieces;
  }
  // Back to input faces, then numbered in input face order (a piece that
  // holds no input face's larger part disappears).
  Eigen::VectorXi perFace = toInputFaces(mesh, piece);
  std::vector<int> renumber(pieces, -1);
  int next = 0;
  for (Eigen::Index f = 0; f < perFace.size(); ++f) {
    int& r = renumber[perFace[f]];
    if (r < 0) r = next++;
    perFace[f] = r;
  }
  return perFace;
}

void writeSeg(const std::string& path, const Eigen::VectorXi& labels) {
  std::string out;
  out.reserve(static_cast<size_t>(labels.size()) * 3);
  char buf[16];
  for (Eigen::Index i = 0; i < labels.size(); ++i) {
    auto r = std::to_chars(buf, buf + sizeof buf, labels[i]);
    out.append(buf, r.ptr);
    out.push_back('\n');
  }
  writeFileAtomically(path, out);
}

std::vector<double> clusterAreaShares(const std::vector<Mesh>& meshes,
                                      const std::vector<Eigen::VectorXi>& triangleLabels, int count) {
  if (meshes.size() != triangleLabels.size())
    throw InvalidInput("clusterAreaShares: " + std::to_string(meshes.size()) + " meshes but " +
                       std::to_string(triangleLabels.size()) + " labelings");
  std::vector<double> shares(static_cast<size_t>(std::max(count, 0)), 0.0);
  for (size_t i = 0; i < meshes.size(); ++i) {
    const std::vector<double> own = shapeClusterShares(meshes[i], triangleLabels[i], count);
    for (size_t l = 0; l < shares.size(); ++l) shares[l] += own[l] / static_cast<double>(meshes.size());
  }
  return shares;
}

std::vector<double> shapeClusterShares(const Mesh& mesh, const Eigen::VectorXi& triangleLabels, int count) {
  if (triangleLabels.size() != mesh.triangleCount())
    throw InvalidInput("clusterAreaShares: " + mesh.source + ": " + std::to_string(triangleLabels.size()) +
                       " labels for " + std::to_string(mesh.triangleCount()) + " triangles");
  std::vector<double> shares(static_cast<size_t>(std::max(count, 0)), 0.0);
  const Eigen::VectorXd area = triangleAreas(mesh);
  const double total = area.sum();
  if (!(total > 0)) return shares;
  for (Eigen::Index t = 0; t < area.size(); ++t) {
    const int l = triangleLabels[t];
    if (l >= 0 && l < count) shares[static_cast<size_t>(l)] += area[t] / total;
  }
  return shares;
}

std::vector<int> vanishedClusters(const std::vector<double>& shares, double minShare) {
  std::vector<int> out;
  for (size_t c = 0; c < shares.size(); ++c)
    if (!(shares[c] >= minShare)) out.push_back(static_cast<int>(c));
  return out;
}

std::array<unsigned char, 3> labelColor(int label) {
  // Twelve well-separated categorical colours (in the spirit of ColorBrewer's
  // "Paired"/"Set1"): saturated enough to tell apart under shading.
  static const unsigned char palette[][3] = {
      {31, 119, 180}, {255, 127, 14}, {44, 160, 44},  {214, 39, 40},  {148, 103, 189}, {140, 86, 75},
      {227, 119, 194}, {188, 189, 34}, {23, 190, 207}, {255, 215, 0}, {0, 0, 128},     {128, 255, 128}};
  constexpr int n = sizeof(palette) / sizeof(palette[0]);
  if (label < 0) return {128, 128, 128};
  const auto& c = palette[label % n];
  return {c[0], c[1], c[2]};
}

void writeLabeledPly(const std::string& path, const Mesh& mesh, const Eigen::VectorXi& inputFaceLabels) {
  if (inputFaceLabels.size() != mesh.inputFaceCount)
    throw InvalidInput(path + ": " + std::to_string(inputFaceLabels.size()) + " labels for a mesh of " +
                       std::to_string(mesh.inputFaceCount) + " faces");
  Eigen::Matrix<unsigned char, Eigen::Dynamic, 3> colors(mesh.F.rows(), 3);
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t) {
    const auto c = labelColor(inputFaceLabels[mesh.inputFace[t]]);
    colors.row(t) << c[0], c[1], c[2];
  }
  saveMesh(mesh, path, MeshFormat::PlyBinary, &colors);
}

void writeLabeledObj(const std::string& path, const Mesh& mesh, const Eigen::VectorXi& inputFaceLabels) {
  requireGeometry(mesh, "writeLabeledObj");
  if (inputFaceLabels.size() != mesh.inputFaceCount)
    throw InvalidInput(path + ": " + std::to_string(inputFaceLabels.size()) + " labels for a mesh of " +
                       std::to_string(mesh.inputFaceCount) + " faces");
  const std::filesystem::path objPath(path);
  const std::string mtlName = objPath.stem().string() + ".mtl";
  std::vector<int> present(inputFaceLabels.data(), inputFaceLabels.data() + inputFaceLabels.size());
  std::sort(present.begin(), present.end());
  present.erase(std::unique(present.begin(), present.end()), present.end());
  std::string mtl = "# coseg: one material per part, coloured as in the .ply and the renders\n";
  for (int l : present) {
    const auto c = labelColor(l);
    mtl += "newmtl " + materialName(l) + "\nKa 0 0 0\nKd " + shortestDouble(c[0] / 255.0) + " " +
           shortestDouble(c[1] / 255.0) + " " + shortestDouble(c[2] / 255.0) + "\nKs 0 0 0\nd 1\nillum 1\n";
  }
  std::string obj = "# coseg: " + std::to_string(mesh.triangleCount()) + " triangles, materials by part\nmtllib " +
                    mtlName + "\n";
  const Eigen::MatrixXd P = filePositions(mesh);  // in the file's units
  for (Eigen::Index v = 0; v < P.rows(); ++v)
    obj += "v " + shortestDouble(P(v, 0)) + " " + shortestDouble(P(v, 1)) + " " + shortestDouble(P(v, 2)) + "\n";
  int current = 0;
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t) {
    const int l = inputFaceLabels[mesh.inputFace[t]];
    if (t == 0 || l != current) obj += "usemtl " + materialName(l) + "\n";
    current = l;
    obj += "f " + std::to_string(mesh.F(t, 0) + 1) + " " + std::to_string(mesh.F(t, 1) + 1) + " " +
           std::to_string(mesh.F(t, 2) + 1) + "\n";
  }
  // The materials first, so that the .obj never names a missing .mtl.
  writeFileAtomically((objPath.parent_path() / mtlName).string(), mtl);
  writeFileAtomically(path, obj);
}

}  // namespace coseg
