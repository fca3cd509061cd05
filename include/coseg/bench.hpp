// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file bench.hpp
/// `coseg bench`: the whole method with its defaults on every category of a
/// labeled data set, scored with `coseg eval`'s metrics, beside the paper's
/// numbers. k for a category is the number of ground-truth labels present in it
/// (after merging parts, with a labeling scheme).
#include <map>
#include <string>
#include <vector>

#include "coseg/pipeline.hpp"

namespace coseg {

struct BenchOptions {
  /// Categories (sub-folders) to run; empty = every sub-folder, in name order.
  std::vector<std::string> categories;
  /// Use only the first N shapes of each category (0 = all).
  int maxShapes = 0;
  /// The paper's Table 1 (category,dataset,accuracy_percent); "" = none.
  std::string paperCsv;
  /// A coarser labeling scheme (`readLabelScheme`'s CSV) applied to the
  /// ground truth before k is counted and the results scored; "" = the data's
  /// own labels. A category it names that is not a folder of the data, or a
  /// part that no shape of its category has (unless `maxShapes` leaves shapes
  /// out), is an error.
  std::string labelScheme;
  /// The method's options; clusters is set per category.
  RunOptions run;
};

/// One category's result; the JSON Lines keys are given in `benchJsonLine`.
struct BenchResult {
  std::string category;
  int shapes = 0;
  double faces = 0;  ///< mean input faces per shape
  int clusters = 0;
  /// Clusters that hold at least kVanishedShare of the area at the end (the
  /// refinement can empty one).
  int clustersUsed = 0;
  double accuracy = 0, accuracyPerShape = 0, randIndexError = 0, initialAccuracy = 0;
  double seconds = 0, peakRssMib = 0;
  /// The paper's accuracy (fraction) for this category, NaN if unknown.
  double paperAccuracy = 0;
};

/// The paper's accuracies by category, as fractions. \throw IoError.
std::map<std::string, double> readPaperTable(const std::string& csvPath);

/// Runs every category. `onResult` is called after each one (to print a row
/// as soon as it is known). \throw IoError for a missing data folder or
/// category.
std::vector<BenchResult> runBench(const std::string& dataDir, const BenchOptions& options,
                                  const std::function<void(const BenchResult&)>& onResult = {},
                                  const ProgressCallback& progress = {});

/// One JSON object with exactly the keys category, shapes, faces, clusters,
/// clusters_used, accuracy, accuracy_per_shape, rand_index_error, initial_accuracy, seconds,
/// peak_rss_mib (accuracies as fractions in [0, 1]).
std::string benchJsonLine(const BenchResult& r);

/// The table header, one row, and the mean row.
std::string benchTableHeader(bool withPaper);
std::string benchTableRow(const BenchResult& r, bool withPaper);
std::string benchTableMean(const std::vector<BenchResult>& results, bool withPaper);

}  // namespace coseg
