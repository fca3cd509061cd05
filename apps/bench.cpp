// SPDX-License-Identifier: GPL-3.0-or-later
// `coseg bench`: runs the method on every category of a labeled data set,
// unsupervised or under guided protocols: a table on stdout, JSON Lines.
#include <algorithm>
#include <functional>
#include <iostream>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "commands.hpp"
#include "coseg/bench.hpp"

namespace coseg::cli {

namespace {

/// `coseg bench --auto-k [auto:LO-HI]`.
void addAutoKOption(CLI::App* bench, BenchOptions& o) {
  bench->add_option_function<std::string>(
         "--auto-k",
         [&o](const std::string& text) {
           o.autoClusters = true;
           setClusters(o.run, text.empty() ? "auto" : text, "--auto-k");
           if (o.run.clusters != 0) throw CLI::ValidationError("--auto-k " + text + ": expected 'auto' or 'auto:LO-HI'");
         },
         "choose k per category (-k auto) instead of the number of truth labels; optionally auto:LO-HI")
      ->expected(0, 1);
}

/// `coseg bench`: the table on stdout, row by row, and the JSON Lines
/// file, rewritten whole after each category.
int benchUnsupervised(const std::string& dataDir, const BenchOptions& options, const std::string& jsonPath,
                         bool quiet) {
  const bool withPaper = !options.paperCsv.empty();
  const bool withHuman = !options.humanDir.empty();
  // The table's header comes with its first row, so a refused run prints
  // nothing on stdout.
  JsonLinesFile jsonLines(jsonPath);
  bool headerPrinted = false;
  Progress progress(quiet);
  std::vector<BenchResult> results;
  try {
    results = coseg::runBench(
        dataDir, options,
        [&](const BenchResult& r) {
          if (!headerPrinted) std::cout << benchTableHeader(withPaper, withHuman) << std::endl;
          headerPrinted = true;
          std::cout << benchTableRow(r, withPaper, withHuman) << std::endl;
          if (r.coarse.clusters > 0)
            std::cout << fmt::format("  coarser level, k = {}: {:.1f}% ({:.1f}% per shape) against the merged truth",
                                     r.coarse.clusters, 100 * r.coarse.accuracy, 100 * r.coarse.accuracyPerShape)
                      << std::endl;
          if (r.heldOut.shapes > 0)
            std::cout << fmt::format("  held out {}: {:.1f}% co-segmented with the others, {:.1f}% labeled by their "
                                     "model ({} alone: {:.1f}%); {:.2f} s a shape, {:.2f} s of it descriptors",
                                     r.heldOut.shapes, 100 * r.heldOut.togetherAccuracy, 100 * r.heldOut.appliedAccuracy,
                                     r.shapes - r.heldOut.shapes, 100 * r.heldOut.solvedAccuracy,
                                     r.heldOut.applySecondsPerShape, r.heldOut.descriptorSecondsPerShape)
                      << std::endl;
          if (r.objective.measured)
            std::cout << fmt::format("  objective per face: truth {:.4f}, run {:.4f} ({}); from the truth it ends at "
                                     "{:.4f} and {:.1f}%; part-level: truth {:.2f}, run {:.2f}",
                                     r.objective.truth / r.objective.faces, r.objective.run / r.objective.faces,
                                     r.objective.truthBetter() ? "the truth is better" : "the run's labels are better",
                                     r.objective.fromTruth / r.objective.faces, 100 * r.objective.fromTruthAccuracy,
                                     r.objective.partTruth, r.objective.partRun)
                      << std::endl;
          jsonLines.add(benchJsonLine(r));
        },
        std::ref(progress));
  } catch (...) {
    jsonLines.abandon();
    throw;
  }
  std::cout << benchTableMean(results, withPaper, withHuman) << std::endl;
  if (options.objective) {
    int better = 0;
    double fromTruth = 0;
    for (const BenchResult& r : results) better += r.objective.truthBetter(), fromTruth += r.objective.fromTruthAccuracy;
    std::cout << fmt::format("objective: the truth is better on {} of {} categories; runs from the truth end at "
                             "{:.1f}% on average",
                             better, results.size(), 100 * fromTruth / std::max<size_t>(results.size(), 1))
              << std::endl;
  }
  return 0;
}

/// `coseg bench --labeled`: a row per category as it ends, the mean, and
/// the JSON Lines rewritten whole after each category.
int benchGuided(const std::string& dataDir, const BenchOptions& options, const std::vector<std::string>& protocol,
                          const std::string& jsonPath, bool quiet) {
  JsonLinesFile jsonLines(jsonPath);
  Progress progress(quiet);
  std::vector<GuidedBenchResult> results;
  bool headerPrinted = false;
  try {
    std::vector<GuidedProtocol> protocols;
    for (const std::string& p : protocol) protocols.push_back(parseGuidedProtocol(p));
    results = runGuidedBench(
        dataDir, protocols, options,
        [&](const GuidedBenchResult& r) {
          if (!headerPrinted)
            std::cout << fmt::format("{:<10} {:<8} {:>8} {:>6} {:>6}  {:<30} {:>7} {:>7}  {}", "category", "labeled",
                                     "accuracy", "min", "max", "per choice", "cold s", "warm s", "parts the labels lack")
                      << std::endl;
          headerPrinted = true;
          std::string each;
          for (const GuidedBenchChoice& c : r.choices) each += fmt::format("{:6.1f}", 100 * c.accuracy);
          std::cout << fmt::format("{:<10} {:<8} {:>8.1f} {:>6.1f} {:>6.1f}  {:<30} {:>7.1f} {:>7.1f}  {}", r.category,
                                   guidedProtocolName(r.protocol), 100 * r.accuracy, 100 * r.accuracyMin, 100 * r.accuracyMax, each, r.secondsCold,
                                   r.secondsWarm, fmt::join(r.partsMissingFromLabels, " "))
                    << std::endl;
          jsonLines.add(guidedBenchJsonLine(r));
        },
        std::ref(progress));
  } catch (...) {
    jsonLines.abandon();
    throw;
  }
  for (const std::string& p : protocol) {
    double mean = 0;
    int n = 0;
    for (const GuidedBenchResult& r : results)
      if (guidedProtocolName(r.protocol) == p) mean += r.accuracy, ++n;
    std::cout << fmt::format("{:<10} {:<8} {:>8.1f}  ({} categories)", "mean", p, 100 * mean / std::max(n, 1), n)
              << std::endl;
  }
  return 0;
}

}  // namespace

CLI::App* addBenchCommand(CLI::App& app, BenchArgs& a) {
  a.options.run.descriptorCache = defaultDescriptorCacheDir();
  auto* bench = app.add_subcommand("bench", "run the method on every category of a labeled data set");
  bench->add_option("data", a.dir, "folder of category folders")->required();
  bench->add_option("--categories", a.options.categories, "comma-separated categories")->delimiter(',');
  bench->add_option("--json", a.json, "write JSON Lines, one object per category");
  bench->add_option("--paper", a.options.paperCsv, "the paper's Table 1 as CSV");
  bench->add_option("--shapes", a.options.maxShapes, "use only the first N shapes of each category (0: all)")
      ->check(CLI::Range(0, 1000000));
  bench->add_option("--label-scheme", a.options.labelScheme,
                    "CSV category,part,merged_into: score against coarser ground truth (k counts the merged parts)");
  bench->add_option("--human", a.options.humanDir,
                    "folder of the benchmark's human segmentations (<id>/<id>_<n>.seg): score against them too");
  bench->add_option("--levels-scheme", a.options.levelsScheme,
                    "CSV as --label-scheme: run at the data's own k, and score the coarser level of as many parts as "
                    "the merges leave (coseg run -k K1,K2) against the merged truth");
  bench->add_option("--held-out", a.options.heldOut,
                    "also label the last N shapes of each category with the model of the others (coseg apply)")
      ->check(CLI::Range(0, 1000000));
  bench->add_flag("--objective", a.options.objective,
                  "also measure the objective the refinement lowers: the truth's against the run's, and a run "
                  "started from the truth (docs/defaults.md)");
  bench->add_option("--labeled", a.labeled,
                    "guided protocols instead, comma-separated: 1 (each of the first 5 shapes labeled in turn), 3 "
                    "(shapes 1-3, ..., 13-15), strokes (5% of each part of the shapes of 1); docs/guided.md")
      ->delimiter(',')
      ->check(CLI::IsMember({"1", "3", "strokes"}));
  addAutoKOption(bench, a.options);
  addMethodOptions(bench, a.options.run);
  bench->footer("Example:\n  coseg bench build/psb --categories Cup,Teddy --shapes 6 --json bench.jsonl");
  return bench;
}

int runBench(const BenchArgs& a, const Globals& globals) {
  if (!a.labeled.empty() && a.options.objective)
    throw InvalidInput("--objective measures the unsupervised run: not with --labeled");
  if (!a.labeled.empty())
    return benchGuided(a.dir, a.options, a.labeled, a.json, globals.chatter.quiet);
  return benchUnsupervised(a.dir, a.options, a.json, globals.chatter.quiet);
}

}  // namespace coseg::cli
