// SPDX-License-Identifier: GPL-3.0-or-later
// The labeling page's state: a family's meshes, the parts, the strokes
// painted on each shape (kept in OUT/strokes as they change) and the last
// run's labels read back from OUT.
#pragma once

#include <Eigen/Core>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "coseg/run_inputs.hpp"

namespace coseg::label {

/// A shape's last run output, per input face.
struct ShapeLabels {
  Eigen::VectorXi labels;      ///< empty when OUT holds none
  Eigen::VectorXf confidence;  ///< empty when OUT holds no `<stem>.conf`
};

/// The family and its strokes. Every public member locks; the meshes never
/// change after construction and may be read without the lock.
class Family {
 public:
  /// Loads the meshes of `family` (as `coseg run` reads it) and the state
  /// kept in `out`: strokes, parts and the last run's labels.
  /// \throw InvalidInput / IoError naming the file at fault.
  Family(const std::string& family, const std::string& out);

  const RunInputs& inputs() const { return inputs_; }
  int size() const { return static_cast<int>(inputs_.meshes.size()); }
  const std::string& out() const { return out_; }
  /// OUT/strokes: the folder `coseg run --labeled` reads.
  std::string strokesDir() const;

  /// The family record the page opens with (docs/label.md, /api/family).
  nlohmann::json familyJson();
  int version();

  /// The mesh as the page draws it (docs/label.md, /api/mesh).
  std::string meshBytes(int shape) const;
  /// The strokes of a shape, a part id per input face (-1 free).
  std::string strokeBytes(int shape);
  /// Sets a shape's strokes from `bytes` (int32 per input face) and writes
  /// its label file. \return the new version. \throw InvalidInput when the
  /// body's length or a label is out of range.
  int setStrokes(int shape, const std::string& bytes);
  /// The last run's labels and confidence (docs/label.md, /api/labels).
  std::string labelBytes(int shape);

  /// Renames, adds and deletes parts: `parts` are the new names, `from[i]`
  /// the old id of new part i or -1. \throw InvalidInput for an empty,
  /// repeated or multi-line name, or a bad `from`.
  void setParts(const std::vector<std::string>& parts, const std::vector<int>& from);

  /// The part names, and whether every part has a painted face somewhere
  /// and some face is painted; `problem` says what is missing otherwise.
  std::vector<std::string> parts();
  bool readyToRun(std::string& problem);
  /// Rereads the labels of OUT after a run, and counts a new version.
  void reloadOutputs();

 private:
  void loadParts();
  void loadStrokes();
  void loadOutputs();
  void writeStrokes(int shape);
  void writeParts();

  RunInputs inputs_;
  std::string out_;
  std::mutex mutex_;
  std::vector<std::string> parts_;
  std::vector<Eigen::VectorXi> strokes_;
  std::vector<ShapeLabels> outputs_;
  int version_ = 1;
};

/// A whole file's bytes. \throw IoError naming it when it cannot be read.
std::string readFile(const std::string& path);

/// The report's palette as "#rrggbb", by label.
std::vector<std::string> paletteHex();

}  // namespace coseg::label
