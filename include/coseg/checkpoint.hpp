// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file checkpoint.hpp
/// A run's state kept on disk as it goes (`coseg run --resume`), so that an
/// interrupted run continues where it stopped and writes the labels a run
/// never interrupted writes (docs/cli.md, "Resuming a run").
///
/// The folder `<out>.coseg-checkpoint/` beside the output folder holds:
///   - `run.key`: what the state belongs to (checkpointKey: the version, the
///     options, every input's bytes, the labels of a guided run);
///   - `shape-<i>.bin`: shape i's descriptors and patches, written as each
///     shape is done (by its owner, spread.hpp);
///   - `restart-k<K>-<r>.bin`: restart r of a run at k = K, its initial and
///     final labels and its iterations, written as each restart ends.
/// Each file is written whole or not at all (a temporary file, renamed). A
/// finished run removes the folder; an interrupted one leaves it.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace coseg {

class Checkpoint {
 public:
  /// The state of the run that `key` names in `folder`: made where it is
  /// absent, taken up where it holds the same key.
  /// \throw InvalidInput naming the folder when it holds the state of a run
  ///        of other inputs or options; IoError when it cannot be made.
  Checkpoint(std::string folder, std::string key);

  const std::string& folder() const { return folder_; }
  /// The bytes kept under `name`, if any.
  std::optional<std::string> read(const std::string& name) const;
  /// Keeps `bytes` under `name`, whole or not at all. \throw IoError.
  void write(const std::string& name, const std::string& bytes) const;
  /// Removes the folder: the run has finished.
  void remove() const;

 private:
  std::string folder_;
};

/// The folder of the checkpoint of a run writing into `outDir`:
/// `<outDir>.coseg-checkpoint` beside it.
std::string checkpointFolder(const std::string& outDir);

/// A key for `Checkpoint`: FNV-1a (hex) of `parts` and of the bytes of
/// every file in `files`, in order. \throw IoError naming a file that
/// cannot be read.
std::string checkpointKey(const std::vector<std::string>& parts, const std::vector<std::string>& files);

}  // namespace coseg
