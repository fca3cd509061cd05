// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/dataset.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "coseg/errors.hpp"
#include "coseg/labels.hpp"
#include "coseg/pipeline.hpp"

namespace coseg {
namespace fs = std::filesystem;

std::vector<Eigen::VectorXi> loadGroundTruthFor(const std::string& gtDir, const std::vector<std::string>& names,
                                                const std::vector<Mesh>& meshes, std::vector<std::string>* partNames) {
  std::vector<Eigen::VectorXi> truth(names.size());
  std::vector<std::string> vocabulary;
  // Labeled files go through one vocabulary in shape order, so this part of
  // the work is sequential; it is cheap next to loading the meshes.
  for (size_t i = 0; i < names.size(); ++i) {
    const fs::path labeled = fs::path(gtDir) / (names[i] + "_labels.txt");
    const fs::path seg = fs::path(gtDir) / (names[i] + ".seg");
    const fs::path cosegGt = fs::path(gtDir) / "gt" / (names[i] + ".seg");
    const fs::path cosegUp = fs::path(gtDir).parent_path() / "gt" / (names[i] + ".seg");
    const int faces = meshes[i].inputFaceCount;
    if (fs::exists(labeled)) {
      truth[i] = readLabeledWithVocabulary(labeled.string(), faces, vocabulary).label;
    } else if (fs::exists(cosegGt) || fs::exists(cosegUp)) {
      truth[i] = readLabels((fs::exists(cosegGt) ? cosegGt : cosegUp).string(), LabelFormat::Coseg, faces).label;
    } else if (fs::exists(seg)) {
      truth[i] = readLabels(seg.string(), detectLabelFormat(seg.string()), faces).label;
    } else {
      throw IoError(gtDir + ": no ground truth for shape '" + names[i] + "' (looked for " + labeled.filename().string() +
                    ", " + seg.filename().string() + " and gt/" + seg.filename().string() + ")");
    }
  }
  if (partNames) *partNames = vocabulary;
  return truth;
}

namespace {
// The per-input-face view of per-triangle labelings that evaluateSet scores.
std::vector<ShapeLabels> shapeLabels(const char* caller, const std::vector<Mesh>& meshes,
                                     const std::vector<Eigen::VectorXi>& truth,
                                     const std::vector<Eigen::VectorXi>& triangleLabels,
                                     const std::vector<std::string>& names) {
  if (truth.size() != meshes.size() || triangleLabels.size() != meshes.size())
    throw InvalidInput(std::string(caller) + ": " + std::to_string(meshes.size()) + " meshes, " +
                       std::to_string(truth.size()) + " truths, " + std::to_string(triangleLabels.size()) + " labelings");
  std::vector<ShapeLabels> shapes(meshes.size());
  for (size_t i = 0; i < meshes.size(); ++i) {
    shapes[i].name = i < names.size() ? names[i] : std::to_string(i);
    shapes[i].mesh = &meshes[i];
    shapes[i].area = inputFaceAreas(meshes[i]);
    shapes[i].truth = truth[i];
    shapes[i].predicted = toInputFaces(meshes[i], triangleLabels[i]);
  }
  return shapes;
}
}  // namespace

SetScore scoreTriangleLabels(const std::vector<Mesh>& meshes, const std::vector<Eigen::VectorXi>& truth,
                             const std::vector<Eigen::VectorXi>& triangleLabels, const std::vector<std::string>& names,
                             bool cutDiscrepancy, const std::vector<std::vector<Eigen::VectorXi>>& human) {
  if (!human.empty() && human.size() != meshes.size())
    throw InvalidInput("scoreTriangleLabels: " + std::to_string(meshes.size()) + " meshes, human segmentations for " +
                       std::to_string(human.size()));
  EvaluateOptions options;
  options.cutDiscrepancy = cutDiscrepancy;
  std::vector<ShapeLabels> shapes = shapeLabels("scoreTriangleLabels", meshes, truth, triangleLabels, names);
  for (size_t i = 0; i < human.size(); ++i) shapes[i].human = human[i];
  return evaluateSet(shapes, options);
}

double setAccuracy(const std::vector<Mesh>& meshes, const std::vector<Eigen::VectorXi>& truth,
                   const std::vector<Eigen::VectorXi>& triangleLabels) {
  EvaluateOptions options;
  options.cutDiscrepancy = false;
  options.accuracyOnly = true;
  return evaluateSet(shapeLabels("setAccuracy", meshes, truth, triangleLabels, {}), options).accuracy;
}

namespace {
// Number of distinct non-negative labels over every shape's truth.
int presentLabelCount(const std::vector<Eigen::VectorXi>& truth) {
  std::set<int> present;
  for (const auto& t : truth)
    for (Eigen::Index f = 0; f < t.size(); ++f)
      if (t[f] >= 0) present.insert(t[f]);
  return static_cast<int>(present.size());
}
}  // namespace

std::map<std::string, PartMerge> readLabelScheme(const std::string& csvPath) {
  std::ifstream in(csvPath);
  if (!in) throw IoError(csvPath + ": cannot open the labeling scheme");
  std::map<std::string, PartMerge> scheme;
  std::string line;
  int lineNo = 0;
  auto fail = [&](const std::string& what) {
    throw IoError(csvPath + ": line " + std::to_string(lineNo) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++lineNo;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::istringstream s(line);
    std::string category, part, into, rest;
    if (!std::getline(s, category, ',') || !std::getline(s, part, ',') || !std::getline(s, into, ',') ||
        std::getline(s, rest))
      fail("expected category,part,merged_into");
    if (lineNo == 1) {
      if (category != "category" || part != "part" || into != "merged_into")
        fail("the header must be category,part,merged_into");
      continue;
    }
    if (category.empty() || part.empty() || into.empty()) fail("an empty field");
    if (part == into) fail("part '" + part + "' is merged into itself");
    PartMerge& merge = scheme[category];
    if (!merge.emplace(part, into).second) fail(category + " part '" + part + "' is merged twice");
  }
  if (lineNo == 0) throw IoError(csvPath + ": empty; expected the header category,part,merged_into");
  for (const auto& [category, merge] : scheme)
    for (const auto& [part, into] : merge)
      if (merge.count(into))
        throw IoError(csvPath + ": " + category + " part '" + part + "' is merged into '" + into +
                      "', which is itself merged away");
  return scheme;
}

std::vector<std::string> mergeParts(LabeledSet& set, const PartMerge& merge) {
  if (merge.empty()) return {};
  if (set.partNames.empty())
    throw InvalidInput("a labeling scheme merges parts by name, and this ground truth has no part names");
  std::vector<std::string> missing;
  for (const auto& [part, into] : merge)
    if (std::find(set.partNames.begin(), set.partNames.end(), part) == set.partNames.end()) missing.push_back(part);
  // Old label -> new label, new labels numbered by first surviving name.
  std::vector<std::string> names;
  std::vector<int> relabel(set.partNames.size());
  for (size_t l = 0; l < set.partNames.size(); ++l) {
    auto m = merge.find(set.partNames[l]);
    const std::string& target = m == merge.end() ? set.partNames[l] : m->second;
    auto it = std::find(names.begin(), names.end(), target);
    relabel[l] = static_cast<int>(it - names.begin());
    if (it == names.end()) names.push_back(target);
  }
  for (auto& t : set.truth)
    for (Eigen::Index f = 0; f < t.size(); ++f)
      if (t[f] >= 0) t[f] = relabel.at(t[f]);
  set.partNames = std::move(names);
  set.labelCount = presentLabelCount(set.truth);
  return missing;
}

std::vector<std::string> labeledSetMeshFiles(const std::string& dir, int maxShapes) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw IoError(dir + ": not a folder");
  const fs::path shapesDir = fs::is_directory(fs::path(dir) / "shapes") ? fs::path(dir) / "shapes" : fs::path(dir);
  std::vector<std::string> files = collectMeshFiles({shapesDir.string()});
  if (maxShapes > 0 && static_cast<int>(files.size()) > maxShapes) files.resize(maxShapes);
  return files;
}

LabeledSet loadLabeledSet(const std::string& dir, int maxShapes) {
  LabeledSet set;
  set.meshFiles = labeledSetMeshFiles(dir, maxShapes);
  for (const auto& f : set.meshFiles) set.names.push_back(fs::path(f).stem().string());
  set.meshes.resize(set.meshFiles.size());
  tbb::parallel_for(size_t(0), set.meshFiles.size(), [&](size_t i) { set.meshes[i] = loadMesh(set.meshFiles[i]); });
  set.truth = loadGroundTruthFor(fs::path(dir).string(), set.names, set.meshes, &set.partNames);
  set.labelCount = presentLabelCount(set.truth);
  return set;
}

}  // namespace coseg
