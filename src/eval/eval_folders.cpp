// SPDX-License-Identifier: GPL-3.0-or-later
// `coseg eval`'s library side: finds the shapes of a ground-truth folder,
// reads their meshes, truth and predictions, and scores the set.
#include "coseg/eval_folders.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <string>
#include <vector>

#include "coseg/errors.hpp"

namespace coseg {
namespace {

namespace fs = std::filesystem;

bool isNumber(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
}

// Numeric ids in numeric order ("2" before "10"), then the others by name.
bool idLess(const std::string& a, const std::string& b) {
  const bool na = isNumber(a), nb = isNumber(b);
  if (na != nb) return na;
  if (na) {
    const std::size_t za = a.find_first_not_of('0'), zb = b.find_first_not_of('0');
    const std::string ta = za == std::string::npos ? "" : a.substr(za);
    const std::string tb = zb == std::string::npos ? "" : b.substr(zb);
    if (ta.size() != tb.size()) return ta.size() < tb.size();
    if (ta != tb) return ta < tb;
  }
  return a < b;
}

std::string lowercaseExtension(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

struct ShapeFiles {
  std::string id;
  fs::path mesh, truth, prediction;
};

}  // namespace

SetScore evaluateFolders(const std::string& groundTruthDir, const std::string& predictionDir,
                         const FolderEvalOptions& options) {
  const fs::path gt(groundTruthDir), pred(predictionDir);
  if (!fs::is_directory(gt)) throw IoError("ground truth '" + groundTruthDir + "' is not a folder");
  if (!fs::is_directory(pred)) throw IoError("predictions '" + predictionDir + "' is not a folder");

  // COSEG layout (shapes/ + gt/) or truth beside the meshes.
  const bool cosegLayout = fs::is_directory(gt / "shapes") && fs::is_directory(gt / "gt");
  const fs::path meshDir = cosegLayout ? gt / "shapes" : gt;
  const fs::path truthDir = cosegLayout ? gt / "gt" : gt;

  std::vector<fs::path> meshPaths;
  for (const fs::directory_entry& entry : fs::directory_iterator(meshDir)) {
    if (!entry.is_regular_file()) continue;
    const std::string e = lowercaseExtension(entry.path());
    if (e == ".off" || e == ".obj" || e == ".ply" || e == ".stl") meshPaths.push_back(entry.path());
  }
  if (meshPaths.empty())
    throw IoError("ground truth '" + meshDir.string() + "' holds no mesh (.off, .obj, .ply, .stl)");
  std::sort(meshPaths.begin(), meshPaths.end());  // a fixed choice if an id has two meshes
  std::vector<ShapeFiles> files;
  for (const fs::path& p : meshPaths) {
    const std::string id = p.stem().string();
    if (std::any_of(files.begin(), files.end(), [&](const ShapeFiles& f) { return f.id == id; })) continue;
    files.push_back({id, p, {}, pred / (id + ".seg")});
  }
  std::sort(files.begin(), files.end(), [](const ShapeFiles& a, const ShapeFiles& b) { return idLess(a.id, b.id); });

  // The truth format: given, or one guess for the whole set.
  LabelFormat format = LabelFormat::Coseg;
  if (options.groundTruthFormat) {
    format = *options.groundTruthFormat;
  } else {
    const bool anyLabeled = std::any_of(files.begin(), files.end(), [&](const ShapeFiles& f) {
      return fs::is_regular_file(truthDir / (f.id + "_labels.txt"));
    });
    if (anyLabeled) {
      format = LabelFormat::Labeled;
    } else {
      for (const ShapeFiles& f : files) {
        const fs::path seg = truthDir / (f.id + ".seg");
        if (fs::is_regular_file(seg) && detectLabelFormat(seg.string()) == LabelFormat::Psb) {
          format = LabelFormat::Psb;
          break;
        }
      }
    }
  }
  for (ShapeFiles& f : files)
    f.truth = truthDir / (format == LabelFormat::Labeled ? f.id + "_labels.txt" : f.id + ".seg");

  // Meshes in parallel (the slow part), each into its own slot.
  const int count = static_cast<int>(files.size());
  std::vector<Mesh> meshes(count);
  std::vector<ShapeLabels> shapes(count);
  tbb::parallel_for(0, count, [&](int s) {
    shapes[s].name = files[s].id;
    try {
      meshes[s] = loadMesh(files[s].mesh.string());
      shapes[s].mesh = &meshes[s];
      shapes[s].area = inputFaceAreas(meshes[s]);
    } catch (const Error& e) {
      shapes[s].error = e.what();
    }
  });

  // Human segmentations first: a missing or malformed one refuses the run.
  if (!options.humanDir.empty()) {
    if (!fs::is_directory(options.humanDir))
      throw IoError("human segmentations '" + options.humanDir + "' is not a folder");
    for (int s = 0; s < count; ++s)
      if (shapes[s].error.empty())
        shapes[s].human = readHumanSegmentations(options.humanDir, files[s].id, meshes[s].inputFaceCount);
  }

  // Labels in id order, so that the Labeled vocabulary is the same every run.
  std::vector<std::string> vocabulary;
  for (int s = 0; s < count; ++s) {
    ShapeLabels& shape = shapes[s];
    if (!shape.error.empty()) continue;
    const int faces = meshes[s].inputFaceCount;
    if (!fs::is_regular_file(files[s].truth)) {
      shape.error = "no ground truth: '" + files[s].truth.string() + "' does not exist";
      continue;
    }
    try {
      shape.truth = format == LabelFormat::Labeled
                        ? readLabeledWithVocabulary(files[s].truth.string(), faces, vocabulary).label
                        : readLabels(files[s].truth.string(), format, faces).label;
    } catch (const Error& e) {
      shape.error = e.what();
      continue;
    }
    if (!fs::is_regular_file(files[s].prediction)) {
      shape.error = "no prediction: '" + files[s].prediction.string() + "' does not exist";
      continue;
    }
    try {
      shape.predicted = readLabels(files[s].prediction.string(), LabelFormat::Psb, faces).label;
    } catch (const Error& e) {
      shape.error = e.what();
    }
  }

  SetScore score = evaluateSet(shapes, options.metrics);
  if (format == LabelFormat::Labeled) score.truthPartNames = vocabulary;
  return score;
}

}  // namespace coseg
