// SPDX-License-Identifier: GPL-3.0-or-later
// readGuide: the label files of `coseg run --labeled`, matched to the
// run's shapes by id, with their formats told apart or refused.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "coseg/guided.hpp"

namespace coseg {
namespace fs = std::filesystem;
namespace {

const char* kLayouts = "<id>_labels.txt, <id>.seg or gt/<id>.seg";

struct LabelFile {
  std::string path, id;
  LabelFormat format = LabelFormat::Labeled;
};

bool endsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

bool isLabelFile(const fs::path& p) {
  const std::string name = p.filename().string();
  return endsWith(name, "_labels.txt") || p.extension() == ".seg";
}

std::string formatName(LabelFormat f) {
  switch (f) {
    case LabelFormat::Labeled: return "labeled (<id>_labels.txt)";
    case LabelFormat::Psb: return "psb (0-based .seg, -1 free)";
    case LabelFormat::Coseg: return "coseg (1-based .seg, 0 free)";
  }
  return "?";
}

/// The format of a `.seg` outside gt/: 0-based when a 0 or a -1 shows it.
LabelFormat detectSeg(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open for reading");
  std::string tok;
  bool any = false;
  while (in >> tok) {
    any = true;
    if (tok == "0" || tok == "-1") return LabelFormat::Psb;
  }
  if (!any) throw IoError(path + ": empty label file");
  throw IoError(path + ": cannot tell whether its labels are 0-based or 1-based (no 0 and no -1 in it); "
                "give --labeled-format psb or coseg");
}

LabelFile describe(const fs::path& p, std::optional<LabelFormat> format) {
  LabelFile f;
  f.path = p.string();
  const std::string name = p.filename().string();
  if (endsWith(name, "_labels.txt")) {
    f.id = name.substr(0, name.size() - 11);
    f.format = LabelFormat::Labeled;
  } else {
    f.id = p.stem().string();
    f.format = p.parent_path().filename() == "gt" ? LabelFormat::Coseg : LabelFormat::Psb;
  }
  std::error_code ec;
  if (fs::file_size(p, ec) == 0 && !ec) throw IoError(f.path + ": empty label file");
  if (format) f.format = *format;
  else if (f.format == LabelFormat::Psb) f.format = detectSeg(f.path);
  return f;
}

/// The label files that `paths` name, each described.
std::vector<LabelFile> collectLabelFiles(const std::vector<std::string>& paths, std::optional<LabelFormat> format) {
  std::vector<LabelFile> files;
  for (const std::string& path : paths) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw IoError(path + ": no such label file or folder");
    if (!fs::is_directory(path, ec)) {
      if (!isLabelFile(path)) throw IoError(path + ": not a label file (" + std::string(kLayouts) + ")");
      files.push_back(describe(path, format));
      continue;
    }
    std::vector<fs::path> found;
    for (const fs::path& dir : {fs::path(path), fs::path(path) / "gt"}) {
      if (!fs::is_directory(dir, ec)) continue;
      for (const fs::directory_entry& e : fs::directory_iterator(dir))
        if (e.is_regular_file() && isLabelFile(e.path())) found.push_back(e.path());
    }
    if (found.empty()) throw IoError(path + ": folder holds no label file (" + std::string(kLayouts) + ")");
    std::sort(found.begin(), found.end());
    for (const fs::path& p : found) files.push_back(describe(p, format));
  }
  return files;
}

/// Parts numbered 0..K-1 without gaps, named part<N>. \throw IoError naming `where`.
void nameNumberedParts(Guide& guide, const std::string& where) {
  int parts = 0;
  for (const Eigen::VectorXi& l : guide.labels)
    if (l.size() > 0) parts = std::max(parts, l.maxCoeff() + 1);
  std::vector<bool> seen(static_cast<size_t>(parts), false);
  for (const Eigen::VectorXi& l : guide.labels)
    for (Eigen::Index t = 0; t < l.size(); ++t)
      if (l[t] >= 0) seen[static_cast<size_t>(l[t])] = true;
  for (int c = 0; c < parts; ++c)
    if (!seen[static_cast<size_t>(c)])
      throw IoError(where + ": part " + std::to_string(c) + " of 0.." + std::to_string(parts - 1) +
                    " labels no face in any label file (number the parts without gaps)");
  for (int c = 0; c < parts; ++c) guide.partNames.push_back("part" + std::to_string(c));
}

}  // namespace

Guide readGuideFiles(const std::vector<std::string>& files, const std::vector<Mesh>& meshes,
                     std::optional<LabelFormat> format) {
  if (files.size() != meshes.size())
    throw InvalidInput("readGuideFiles: " + std::to_string(files.size()) + " files for " +
                       std::to_string(meshes.size()) + " meshes");
  Guide guide;
  guide.labels.resize(meshes.size());
  guide.files = files;
  std::optional<LabelFile> first;
  // Read in the shapes' order, so that the vocabulary follows it.
  for (size_t i = 0; i < meshes.size(); ++i) {
    if (files[i].empty()) continue;
    const LabelFile f = describe(files[i], format);
    if (first && f.format != first->format)
      throw IoError(f.path + ": is " + formatName(f.format) + ", " + first->path + " is " + formatName(first->format) +
                    ": the label files mix formats");
    if (!first) first = f;
    const FaceLabels read = readPartialLabels(f.path, f.format, meshes[i].inputFaceCount, &guide.partNames);
    if (read.label.size() == 0 || read.label.maxCoeff() < 0) throw IoError(f.path + ": labels no face");
    guide.labels[i] = read.label;
  }
  if (!first) throw InvalidInput("no label file for any shape");
  if (first->format != LabelFormat::Labeled) nameNumberedParts(guide, first->path);
  return guide;
}

Guide guideFromArrays(const std::vector<Eigen::VectorXi>& labels, const std::vector<Mesh>& meshes) {
  if (labels.size() != meshes.size())
    throw InvalidInput("labeled: " + std::to_string(labels.size()) + " labelings for " + std::to_string(meshes.size()) +
                       " meshes");
  Guide guide;
  guide.labels = labels;
  guide.files.resize(meshes.size());
  bool any = false;
  for (size_t i = 0; i < labels.size(); ++i) {
    const Eigen::VectorXi& l = labels[i];
    if (l.size() == 0) continue;
    const std::string where = "labeled[" + std::to_string(i) + "]";
    if (l.size() != meshes[i].inputFaceCount)
      throw InvalidInput(where + ": " + std::to_string(l.size()) + " labels, the mesh has " +
                         std::to_string(meshes[i].inputFaceCount) + " faces");
    if (l.minCoeff() < -1) throw InvalidInput(where + ": label " + std::to_string(l.minCoeff()) + " below -1 (-1 is free)");
    any = any || l.maxCoeff() >= 0;
  }
  if (!any) throw InvalidInput("labeled: no labeled face");
  try {
    nameNumberedParts(guide, "labeled");
  } catch (const IoError& e) {
    throw InvalidInput(e.what());
  }
  return guide;
}

Guide readGuide(const std::vector<std::string>& paths, const std::vector<std::string>& names,
                const std::vector<Mesh>& meshes, std::optional<LabelFormat> format) {
  if (names.size() != meshes.size())
    throw InvalidInput("readGuide: " + std::to_string(names.size()) + " names for " + std::to_string(meshes.size()) +
                       " meshes");
  const std::vector<LabelFile> files = collectLabelFiles(paths, format);
  std::map<std::string, size_t> shapeOf;
  for (size_t i = 0; i < names.size(); ++i) shapeOf.emplace(names[i], i);
  std::vector<std::string> perShape(meshes.size());
  for (const LabelFile& f : files) {
    if (f.format != files.front().format)
      throw IoError(f.path + ": is " + formatName(f.format) + ", " + files.front().path + " is " +
                    formatName(files.front().format) + ": the label files mix formats");
    const auto it = shapeOf.find(f.id);
    if (it == shapeOf.end()) throw IoError(f.path + ": matches no input shape (no shape named '" + f.id + "')");
    if (!perShape[it->second].empty())
      throw IoError(f.path + ": a second label file for shape '" + f.id + "' (the first is " + perShape[it->second] +
                    ")");
    perShape[it->second] = f.path;
  }
  return readGuideFiles(perShape, meshes, format);
}

}  // namespace coseg
