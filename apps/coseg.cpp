// SPDX-License-Identifier: GPL-3.0-or-later
// coseg: the command-line tool. Thin: it parses flags onto the library's
// options structs, calls the library, and turns exceptions into one line on
// stderr and a non-zero exit.
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <limits>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "coseg/bench.hpp"
#include "coseg/dataset.hpp"
#include "coseg/describe_io.hpp"
#include "coseg/descriptors.hpp"
#include "coseg/dual_graph.hpp"
#include "coseg/errors.hpp"
#include "coseg/eval.hpp"
#include "coseg/eval_folders.hpp"
#include "coseg/labels.hpp"
#include "coseg/memory.hpp"
#include "coseg/model.hpp"
#include "coseg/outputs.hpp"
#include "coseg/pipeline.hpp"
#include "coseg/render.hpp"
#include "coseg/run_inputs.hpp"
#include "coseg/synthetic.hpp"
#include "coseg/version.hpp"

namespace fs = std::filesystem;
using namespace coseg;

namespace {

/// Progress on stderr: on a terminal one updating line per stage (a bar,
/// items done of all, seconds since the start), plain lines otherwise.
class Progress {
 public:
  explicit Progress(bool quiet) : quiet_(quiet), tty_(::isatty(2)), start_(std::chrono::steady_clock::now()) {}
  void operator()(const std::string& stage, int done, int total) {
    if (quiet_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    if (tty_) {
      constexpr int kWidth = 24;
      const int filled = total > 0 ? std::clamp(kWidth * done / total, 0, kWidth) : kWidth;
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
      std::cerr << fmt::format("\r{:<12} [{}{}] {:>4}/{:<4} {:7.1f} s", stage, std::string(filled, '#'),
                               std::string(kWidth - filled, '.'), done, total, seconds)
                << (done == total ? "\n" : "") << std::flush;
    } else if (done == total || done == 0 || stage != last_) {
      std::cerr << fmt::format("coseg: {} {}/{}\n", stage, done, total);
    }
    last_ = stage;
  }

 private:
  bool quiet_, tty_;
  std::chrono::steady_clock::time_point start_;
  std::mutex mutex_;
  std::string last_;
};

/// What the global --quiet and --verbose ask for.
struct Chatter {
  bool quiet = false, verbose = false;
};

/// Set by SIGINT and SIGTERM while `coseg run` works; the library reads it
/// between steps (CancelFlag, pipeline.hpp). A second signal ends the
/// process at once.
CancelFlag gCancel{false};
volatile std::sig_atomic_t gSignal = 0;

extern "C" void onSignal(int signal) {
  if (gSignal != 0) {
    std::signal(signal, SIG_DFL);
    std::raise(signal);
    return;
  }
  gSignal = signal;
  gCancel.store(true);
}

void catchInterrupts() {
  struct sigaction action {};
  action.sa_handler = onSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

nlohmann::json optionsJson(const RunOptions& o, int threads) {
  nlohmann::json j = runOptionsJson(o);
  j["threads"] = threads;
  return j;
}

/// --seed: a plain non-negative decimal integer that fits 64 bits. CLI11
/// alone would wrap "-1" and an overflowing value to 2^64-1 (and read a
/// leading 0 as octal), so the text is checked and rewritten in canonical
/// decimal before CLI11 converts it.
CLI::Validator seedText() {
  return CLI::Validator(
      [](std::string& text) {
        uint64_t value = 0;
        const char* end = text.data() + text.size();
        const bool digits = !text.empty() && std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
        const auto [at, ec] = std::from_chars(text.data(), end, value);
        if (!digits || ec != std::errc() || at != end)
          return "Value " + text + " is not an integer in [0, 18446744073709551615]";
        text = std::to_string(value);
        return std::string();
      },
      "UINT64");
}

/// A finite floating-point value in [lo, hi]: CLI::Range lets nan through.
CLI::Validator finiteIn(double lo, double hi, const std::string& description) {
  return CLI::Validator(
      [lo, hi](std::string& text) {
        double value = 0;
        if (!CLI::detail::lexical_cast(text, value) || !std::isfinite(value) || value < lo || value > hi)
          return hi == std::numeric_limits<double>::max()
                     ? fmt::format("Value {} is not a finite number >= {}", text, lo)
                     : fmt::format("Value {} is not a finite number in [{}, {}]", text, lo, hi);
        return std::string();
      },
      description);
}

void addMethodOptions(CLI::App* cmd, RunOptions& o) {
  // Applied as soon as it is parsed, so that the other flags, set after
  // parsing, override the preset wherever they stand on the line.
  cmd->add_option_function<std::string>(
         "--preset", [&o](const std::string& name) { applyPreset(o, parsePreset(name)); },
         "method defaults: default (coseg's) or paper (the published method as written; docs/cli.md)")
      ->check(CLI::IsMember({"default", "paper"}))
      ->trigger_on_parse();
  cmd->add_option("--seed", o.seed, "seed of every randomized step")->capture_default_str()->transform(seedText());
  cmd->add_option("--iterations", o.iterations, "maximum refinement iterations (0: initial co-segmentation only)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100));
  cmd->add_option("--restarts", o.restarts,
                  "runs with different seeds; the one whose part boundaries follow concave creases best is kept")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  cmd->add_option("--patches", o.patches.patches, "primitive patches per shape")->capture_default_str()->check(CLI::Range(2, 1000));
  cmd->add_option("--smoothness", o.refine.smoothness, "weight omega of the smoothness term (Eq. 5)")
      ->capture_default_str()
      ->check(finiteIn(0.0, std::numeric_limits<double>::max(), "FLOAT >= 0"));
  cmd->add_option("--split-merge", o.refine.splitMergeCandidates,
                  "split-and-merge moves tried per round once the iterations settle (0: the paper's iteration alone)")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  cmd->add_option("--context", o.refine.contextWeight,
                  "weight of the label context in the last refinement pass (0: off)")
      ->capture_default_str()
      ->check(finiteIn(0.0, 100.0, "FLOAT in [0 - 100]"));
  cmd->add_option_function<std::string>(
         "--auto-k-criterion",
         [&o](const std::string& name) {
           try {
             o.clusterCount.criterion = parseClusterCountCriterion(name);
           } catch (const InvalidInput& e) {
             throw CLI::ValidationError("--auto-k-criterion", e.what());
           }
         },
         "with -k auto: how candidates are compared (finest-stable, stability, eigengap; docs/cluster-count.md)")
      ->default_str(clusterCountCriterionName(o.clusterCount.criterion));
  cmd->add_option("--auto-k-resamples", o.clusterCount.resamples, "with -k auto: subsets of shapes for the stability")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--auto-k-keep", o.clusterCount.keepShapes,
                  "with -k auto: fraction of the shapes each subset for the stability keeps")
      ->capture_default_str()
      ->check(finiteIn(0.01, 1.0, "FLOAT in [0.01 - 1]"));
  cmd->add_option("--labeled-weight", o.guided.labeledWeight,
                  "with --labeled: how many times a labeled face counts in the parts' models")
      ->capture_default_str()
      ->check(finiteIn(1e-3, 1e6, "FLOAT in [0.001 - 1e6]"));
  cmd->add_option("--extra-clusters", o.guided.extraClusters,
                  "with --labeled: clusters beyond k in the unsupervised start (-1: no such start)")
      ->capture_default_str()
      ->check(CLI::Range(-1, 64));
  cmd->add_option("--cache", o.descriptorCache, "folder to cache per-mesh descriptors in")->capture_default_str();
  cmd->add_flag_callback("--no-cache", [&o] { o.descriptorCache.clear(); }, "compute descriptors without the cache");
}

/// "LO-HI", the default range of -k auto.
std::string defaultKRange() {
  const ClusterCountOptions d;
  return std::to_string(d.minClusters) + "-" + std::to_string(d.maxClusters);
}

/// Applies a -k value ("N", "auto", "auto:LO-HI"); a bad one is refused
/// as a usage error naming the flag.
void setClusters(RunOptions& o, const std::string& text, const std::string& flag, std::vector<int>* coarser = nullptr) {
  try {
    const ClusterArgument a = parseClusterArgument(text, flag);
    if (!a.coarser.empty() && !coarser) throw InvalidInput(flag + " " + text + ": one number of parts here");
    if (coarser) *coarser = a.coarser;
    o.clusters = a.clusters;
    o.clusterCount.minClusters = a.minClusters;
    o.clusterCount.maxClusters = a.maxClusters;
  } catch (const InvalidInput& e) {
    throw CLI::ValidationError(e.what());
  }
}

/// `coseg run -k`: a number of parts, or auto / auto:LO-HI.
void addClustersOption(CLI::App* run, RunOptions& o, std::vector<int>& coarser, std::string& given) {
  run->add_option_function<std::string>(
         "-k,--clusters",
         [&o, &coarser, &given](const std::string& text) {
           given = text;
           setClusters(o, text, "-k/--clusters", &coarser);
         },
         "number of parts (2-64); several (3,6) for nested levels; or auto / auto:LO-HI to choose it (default "
         "range " + defaultKRange() + "); with --labeled, optional: the labels name the parts");
}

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

/// `coseg demo`'s flags.
struct DemoArgs {
  std::string out = "coseg-demo", kind = "goblet";
  int shapes = 8, faces = 0;
  uint64_t seed = 1;
};

CLI::App* addDemoCommand(CLI::App& app, DemoArgs& a) {
  auto* demo = app.add_subcommand("demo", "write a synthetic shape family with ground truth");
  demo->add_option("-o,--out", a.out, "output folder")->capture_default_str();
  demo->add_option("--kind", a.kind, "goblet, table or animal")->capture_default_str();
  demo->add_option("-n,--shapes", a.shapes, "number of shapes")->capture_default_str()->check(CLI::Range(1, 1000));
  demo->add_option("--seed", a.seed, "seed")->capture_default_str()->transform(seedText());
  demo->add_option("--faces", a.faces, "about this many faces per shape, within 20% (0: 2,000 to 20,000)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000000));
  demo->footer("Example:\n  coseg demo --kind animal -n 10 -o family/");
  return demo;
}

int runDemo(const DemoArgs& a, const Chatter& chatter) {
  SyntheticOptions so;
  so.kind = parseSyntheticKind(a.kind);
  so.shapes = a.shapes;
  so.seed = a.seed;
  if (a.faces > 0) {  // within 20% of `faces`, on even counts
    so.minFaces = std::max(500, (a.faces * 4 / 5) & ~1);
    so.maxFaces = std::max(so.minFaces + 2, (a.faces * 6 / 5) & ~1);
  }
  const auto family = syntheticFamily(so);
  writeFamily(family, a.out);
  if (!chatter.quiet)
    std::cout << "coseg demo: wrote " << family.size() << " " << a.kind << " shapes (" << family.front().partNames.size()
              << " parts) to " << a.out << "\n";
  return 0;
}

/// `coseg bench`: the table on stdout, row by row, and the JSON Lines file.
/// `coseg bench --json`: the JSON Lines file is rewritten whole
/// (atomically) after each line, so a reader never sees a half-written
/// line. It is created empty first (an unwritable path fails at once), and
/// removed again if the run fails before its first line (`abandon`).
class JsonLinesFile {
 public:
  explicit JsonLinesFile(std::string path) : path_(std::move(path)) {
    if (!path_.empty()) writeFileAtomically(path_, "");
  }
  void add(const std::string& line) {
    if (path_.empty()) return;
    lines_ += line + "\n";
    writeFileAtomically(path_, lines_);
  }
  void abandon() {
    std::error_code ec;
    if (!path_.empty() && lines_.empty()) fs::remove(path_, ec);
  }

 private:
  std::string path_, lines_;
};

int runBenchCommand(const std::string& dataDir, const BenchOptions& options, const std::string& jsonPath,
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
    results = runBench(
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
          jsonLines.add(benchJsonLine(r));
        },
        std::ref(progress));
  } catch (...) {
    jsonLines.abandon();
    throw;
  }
  std::cout << benchTableMean(results, withPaper, withHuman) << std::endl;
  return 0;
}

/// `coseg bench --labeled`: a row per category as it ends, the mean, and
/// the JSON Lines rewritten whole after each category.
int runGuidedBenchCommand(const std::string& dataDir, const BenchOptions& options, const std::vector<std::string>& protocol,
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

/// --verbose: per restart its seed and crease score, per iteration its
/// energy, and the seconds per stage.
void printRunDetails(const CoSegmentation& result) {
  if (!result.clusterCount.candidates.empty()) {
    std::string scores;
    for (const ClusterCountCandidate& c : result.clusterCount.candidates)
      scores += fmt::format("{}{} {:.3f}", scores.empty() ? "" : ", ", c.clusters, c.score);
    std::cerr << fmt::format("coseg: k = {} chosen ({}) in {:.1f} s; score by k: {}\n", result.clusters,
                             clusterCountCriterionName(result.clusterCount.criterion), result.seconds.clusterCount,
                             scores);
  }
  for (size_t r = 0; r < result.restarts.size(); ++r)
    std::cerr << fmt::format("coseg: restart {}: seed {}, crease {:.4f}, energy {:.6g}{}\n", r + 1,
                             result.restarts[r].seed, result.restarts[r].crease, result.restarts[r].energy,
                             static_cast<int>(r) == result.chosenRestart ? " (kept)" : "");
  for (size_t i = 0; i < result.iterations.size(); ++i)
    std::cerr << fmt::format("coseg: iteration {}: energy {:.6g}, changed area {:.4f}, {} clusters\n", i + 1,
                             result.iterations[i].energy, result.iterations[i].changedArea,
                             result.iterations[i].activeClusters);
  const StageSeconds& s = result.seconds;
  std::cerr << fmt::format("coseg: seconds: graph {:.1f}, descriptors {:.1f}, patches {:.1f}, initial {:.1f}, "
                           "refine {:.1f}, total {:.1f}\n",
                           s.graph, s.descriptors, s.patches, s.initial, s.refine, s.total);
}

/// One warning line per mesh with defects that loading kept or repaired
/// (docs/mesh.md, "Defects"), quiet or not.
void warnOfDefects(const std::vector<Mesh>& meshes) {
  for (const Mesh& m : meshes) {
    const std::string line = describeDefects(m.defects);
    if (!line.empty()) std::cerr << "coseg: warning: " << m.source << ": " << line << "\n";
  }
}

/// A descriptor cache that cannot be written is left out, with a warning,
/// before the heavy work.
void checkCacheFolder(std::string& cache) {
  if (cache.empty()) return;
  try {
    checkOutputFolder(cache);
  } catch (const IoError& e) {
    std::cerr << "coseg: warning: the descriptor cache is not usable (" << e.what() << "); going on without it\n";
    cache.clear();
  }
}

/// What `coseg run` takes beyond the method's options: part names, and
/// the coarser levels of `-k 3,6`.
struct RunExtras {
  std::vector<std::string> partNames;
  std::vector<int> coarser;
  /// -k as given ("" when not), and `--labeled PATH...` with its format.
  std::string clustersText;
  std::vector<std::string> labeled;
  std::string labeledFormat;
};

/// `coseg run --labeled PATH... [--labeled-format F]`.
void addLabeledOptions(CLI::App* run, RunExtras& extras) {
  run->add_option("--labeled", extras.labeled,
                  "label files or folders of them (<id>_labels.txt, <id>.seg, gt/<id>.seg; faces may be left free): "
                  "co-segment so that the set follows these parts (docs/guided.md)");
  run->add_option("--labeled-format", extras.labeledFormat, "labeled, psb or coseg (default: told from each file)")
      ->check(CLI::IsMember({"labeled", "psb", "coseg"}));
}

/// The checks of -k, --names and --labeled together, before any work.
void checkPartsFlags(const RunOptions& o, const RunExtras& extras) {
  if (extras.labeled.empty()) {
    if (extras.clustersText.empty()) throw CLI::RequiredError("-k/--clusters (or --labeled)");
    return;
  }
  if (!extras.clustersText.empty() && (o.clusters == 0 || !extras.coarser.empty()))
    throw CLI::ValidationError("-k " + extras.clustersText,
                               "with --labeled, -k is one number or absent: the labels name the parts");
  if (!extras.partNames.empty())
    throw CLI::ValidationError("--names", "with --labeled, the parts' names come from the label files");
}

std::optional<LabelFormat> labeledFormatOf(const std::string& name) {
  if (name.empty()) return std::nullopt;
  if (name == "labeled") return LabelFormat::Labeled;
  if (name == "psb") return LabelFormat::Psb;
  return LabelFormat::Coseg;
}

int runRun(const std::vector<std::string>& inputs, RunOptions& o, const std::string& out, const std::string& gt,
           int threads, double maxMemoryGiB, const OutputOptions& outputs, const RunExtras& extras,
           const Chatter& chatter) {
  const std::vector<std::string>& partNames = extras.partNames;
  // Check the output folder and every input before any heavy work.
  checkOutputFolder(out);
  if (!partNames.empty() && o.clusters == 0)
    throw InvalidInput("--names needs -k N: under -k auto the number of parts is known only after the run");
  if (!partNames.empty() && static_cast<int>(partNames.size()) != o.clusters)
    throw InvalidInput(fmt::format("--names gives {} names for k = {} parts", partNames.size(), o.clusters));
  RunInputs shapes;
  for (const std::string& input : inputs) addMeshFiles(shapes, input);
  checkRunInputs(shapes);
  warnOfDefects(shapes.meshes);
  checkCacheFolder(o.descriptorCache);
  const std::uint64_t estimate = checkRunFits(shapes.meshes, o, threads, maxMemoryGiB);
  if (chatter.verbose) {
    std::cerr << fmt::format("coseg: estimated peak memory {:.0f} MiB\n", static_cast<double>(estimate) / (1 << 20));
    for (const Mesh& m : shapes.meshes)
      std::cerr << fmt::format("coseg: {}: {} faces, {} triangles, {} vertices\n", m.source, m.inputFaceCount,
                               m.triangleCount(), m.vertexCount());
  }
  const SetScorer scorer = gt.empty() ? SetScorer() : groundTruthScorer(gt, shapes);
  const std::vector<Mesh>& meshes = shapes.meshes;
  const bool guided = !extras.labeled.empty();
  const Guide guide = guided ? readGuide(extras.labeled, shapes.names, meshes, labeledFormatOf(extras.labeledFormat)) : Guide{};
  Progress progress(chatter.quiet);
  catchInterrupts();
  CosegModel model;
  const CoSegmentation result =
      guided ? coSegmentGuided(meshes, guide, o, scorer, std::ref(progress), shapes.files, &gCancel, &model)
             : coSegment(meshes, o, scorer, std::ref(progress), shapes.files, &gCancel, &model);
  if (!guided) model.names = partNames;
  OutputOptions written = outputs;
  if (guided) {
    written.confidence = result.confidence;
    written.extra["guided"] = guidedReportJson(guide, shapes.names, result);
  }
  written.estimatedPeakMib = static_cast<double>(estimate) / (1 << 20);
  written.model = &model;
  ClusterHierarchy hierarchy;
  if (!extras.coarser.empty()) {
    hierarchy = clusterHierarchy(model.set, extras.coarser);
    written.hierarchy = &hierarchy;
  }
  writeRunOutputs(out, shapes.names, meshes, result, optionsJson(o, threads), written, &gCancel);
  if (chatter.verbose) printRunDetails(result);
  if (!chatter.quiet) {
    const std::string kHow =
        guided ? fmt::format(" (the parts of {} labeled shapes)", guide.labeledShapes())
               : o.clusters == 0 ? " (chosen by " + clusterCountCriterionName(result.clusterCount.criterion) + ")" : "";
    std::cout << fmt::format("coseg run: {} shapes, k = {}{}, {} iterations, {:.1f} s", meshes.size(), result.clusters, kHow,
                             result.iterations.size(), result.seconds.total);
    if (!gt.empty() && !result.iterations.empty() && std::isfinite(result.iterations.back().accuracy))
      std::cout << fmt::format(", accuracy {:.1f}% (initial {:.1f}%)", 100 * result.iterations.back().accuracy,
                               100 * result.initialAccuracy);
    else if (!gt.empty())
      std::cout << fmt::format(", accuracy {:.1f}%", 100 * result.initialAccuracy);
    const bool render = outputs.render || outputs.report;
    std::cout << "\ncoseg run: wrote " << out << "/ (" << meshes.size() << " .seg + .ply"
              << (outputs.obj ? " + .obj/.mtl" : "") << ", coseg.json, model.coseg" << (render ? ", PNG renders" : "")
              << (outputs.report ? ", report.html" : "")
              << (extras.coarser.empty() ? "" : fmt::format(", levels k = {} as <stem>.k<K>.seg", fmt::join(extras.coarser, ", ")))
              << ")\n";
  }
  for (int i : result.warned)
    std::cerr << fmt::format("coseg run: warning: {}: {:.1f}% of its area is like no labeled part (a part the labeled "
                             "shapes lack?); those faces have confidence 0 in {}.conf\n",
                             meshes[i].source, 100 * result.unlabeledShare[i], shapes.names[i]);
  const std::vector<int> vanished = vanishedClusters(clusterAreaShares(meshes, result.labels, result.clusters));
  if (!vanished.empty())
    std::cerr << fmt::format("coseg run: warning: {} of the k = {} clusters hold at least {}% of the area; {} {} "
                             "ended (nearly) empty (coseg.json: cluster_share)\n",
                             result.clusters - static_cast<int>(vanished.size()), result.clusters, 100 * kVanishedShare,
                             vanished.size() == 1 ? "cluster" : "clusters", fmt::join(vanished, ", "));
  return 0;
}

struct ApplyArgs {
  std::string model, out = "coseg-apply-out", cache = defaultDescriptorCacheDir();
  std::vector<std::string> inputs;
  OutputOptions outputs;
};

CLI::App* addApplyCommand(CLI::App& app, ApplyArgs& a) {
  auto* apply = app.add_subcommand("apply", "label new meshes with the model of a solved set (model.coseg)");
  apply->add_option("--model", a.model, "model.coseg, as `coseg run` wrote it")->required();
  apply->add_option("inputs", a.inputs, "mesh files, folders of them, or @LIST, as for `coseg run`")->required();
  apply->add_option("-o,--out", a.out, "output folder")->capture_default_str();
  apply->add_flag("--render", a.outputs.render, "write a PNG per shape and a contact sheet");
  apply->add_flag("--report", a.outputs.report, "write report.html (implies --render)");
  apply->add_flag("--obj", a.outputs.obj, "also write <stem>.obj + <stem>.mtl, one material per part");
  apply->add_option("--cache", a.cache, "folder to cache per-mesh descriptors in")->capture_default_str();
  apply->add_flag_callback("--no-cache", [&a] { a.cache.clear(); }, "compute descriptors without the cache");
  apply->footer("Example:\n  coseg run chairs/ -k 3 -o out/\n  coseg apply --model out/model.coseg new-chairs/ -o new-out/");
  return apply;
}

int runApply(ApplyArgs a, int threads, const Chatter& chatter) {
  checkOutputFolder(a.out);
  const CosegModel model = readModel(a.model);
  RunInputs shapes;
  for (const std::string& input : a.inputs) addMeshFiles(shapes, input);
  checkRunInputs(shapes, 1);
  warnOfDefects(shapes.meshes);
  checkCacheFolder(a.cache);
  Progress progress(chatter.quiet);
  catchInterrupts();
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<AppliedShape> applied =
      applyModel(model, shapes.meshes, shapes.files, a.cache, std::ref(progress), &gCancel);
  CoSegmentation result;
  for (const AppliedShape& s : applied) {
    result.labels.push_back(s.result.labels);
    a.outputs.confidence.push_back(s.result.confidence);
  }
  result.initialAccuracy = std::numeric_limits<double>::quiet_NaN();
  result.seconds.total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  a.outputs.extra = applyReportJson(a.model, model, shapes.names, applied);
  writeRunOutputs(a.out, shapes.names, shapes.meshes, result, optionsJson(model.options, threads), a.outputs, &gCancel);
  for (size_t i = 0; i < applied.size(); ++i)
    if (!applied[i].fits)
      std::cerr << fmt::format("coseg apply: warning: {}: its faces fit the model poorly (fit {:.3f}; the set's "
                               "shapes fit {:.3f} at least); its labels may not follow the set's parts\n",
                               shapes.meshes[i].source, applied[i].result.fit, model.set.shapeFits.front());
  if (!chatter.quiet)
    std::cout << fmt::format("coseg apply: {} shapes labeled with {} (k = {}), {:.1f} s\ncoseg apply: wrote {}/ "
                             "(.seg + .ply + .conf, coseg.json)\n",
                             applied.size(), a.model, model.options.clusters, result.seconds.total, a.out);
  return 0;
}

struct BenchArgs {
  BenchOptions options;
  std::string dir, json;
  std::vector<std::string> labeled;
};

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

/// The global options: they may come before or after the subcommand.
void addGlobalOptions(CLI::App& app, int& threads, Chatter& chatter) {
  app.fallthrough();
  app.add_option("--threads", threads, "worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  auto* quiet = app.add_flag("-q,--quiet", chatter.quiet, "errors and warnings only: no progress, no summary");
  app.add_flag("-v,--verbose", chatter.verbose, "also each mesh read, each restart and iteration, seconds per stage")
      ->excludes(quiet);
  app.set_version_flag("--version", std::string("coseg ") + version() + " (commit " + gitCommit() + ")",
                       "print the version and the commit, and exit");
}

/// One line on stderr for what stopped a subcommand, and its exit code.
int reportFailure(const std::exception_ptr& failure) {
  try {
    std::rethrow_exception(failure);
  } catch (const Cancelled&) {
    // Nothing was written: the outputs are written after the last step.
    std::cerr << "coseg: interrupted by " << (gSignal == SIGTERM ? "SIGTERM" : "SIGINT") << "; nothing written\n";
    return 128 + (gSignal != 0 ? static_cast<int>(gSignal) : SIGINT);
  } catch (const coseg::Error& e) {
    std::cerr << "coseg: " << e.what() << "\n";
    return static_cast<int>(exitCodeFor(e));
  } catch (const std::bad_alloc& e) {
    std::cerr << "coseg: not enough memory (" << e.what() << ")\n";
    return static_cast<int>(ExitCode::OutOfMemory);
  } catch (const std::exception& e) {
    std::cerr << "coseg: error: " << e.what() << "\n";
    return static_cast<int>(exitCodeFor(e));
  } catch (...) {
    std::cerr << "coseg: error: an unknown exception\n";
    return static_cast<int>(ExitCode::BadInput);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"coseg: unsupervised co-segmentation of a family of 3D shapes (Meng et al. 2013)"};
  app.require_subcommand(1);
  int threads = 0;
  Chatter chatter;
  addGlobalOptions(app, threads, chatter);

  DemoArgs demoArgs;
  CLI::App* demo = addDemoCommand(app, demoArgs);

  // coseg run
  RunOptions runOptions;
  runOptions.descriptorCache = defaultDescriptorCacheDir();
  std::vector<std::string> inputs;
  std::string runOut = "coseg-out", runGt;
  OutputOptions outputs;
  auto* run = app.add_subcommand("run", "co-segment a set of meshes");
  run->add_option("inputs", inputs,
                  "mesh files (.off .obj .ply .stl .gltf .glb), folders of them (taken in name order), or @LIST: "
                  "a text file naming one mesh file or folder per line")
      ->required();
  RunExtras extras;
  addClustersOption(run, runOptions, extras.coarser, extras.clustersText);
  addLabeledOptions(run, extras);
  run->add_option("-o,--out", runOut, "output folder")->capture_default_str();
  run->add_option("--gt", runGt, "folder with ground truth (<id>_labels.txt, <id>.seg or gt/<id>.seg): score every iteration");
  run->add_flag("--render", outputs.render, "write a PNG per shape and a contact sheet");
  run->add_flag("--report", outputs.report, "write report.html (implies --render)");
  run->add_flag("--obj", outputs.obj, "also write <stem>.obj + <stem>.mtl, one material per part");
  run->add_option("--names", extras.partNames, "a name per part, comma-separated (k names): kept in model.coseg")
      ->delimiter(',');
  double maxMemoryGiB = 0;
  run->add_option("--max-memory", maxMemoryGiB,
                  "GiB the run may use (0: what the machine has free); a set estimated to need more is refused")
      ->capture_default_str()
      ->check(finiteIn(0.0, 1e6, "FLOAT in [0 - 1e6]"));
  addMethodOptions(run, runOptions);
  // Defined last, so that its callback runs after the other flags are set,
  // and before the required inputs and -k are checked.
  run->add_flag_callback(
      "--print-defaults",
      [&runOptions] {
        std::cout << runOptionsJson(runOptions).dump(2) << "\n";
        throw CLI::Success();
      },
      "print every option of the run (the defaults, with the flags given applied) as JSON, and exit");
  run->footer("Examples:\n  coseg run family/ -k 3 -o out/ --gt family/ --report\n"
              "  coseg run chairs/ --labeled chair-labels/ -o out/\n"
              "  coseg run @chairs.txt -k 4 --obj -o chairs-out/");

  ApplyArgs applyArgs;
  CLI::App* apply = addApplyCommand(app, applyArgs);

  // coseg eval
  std::string gtDir, predDir, gtFormat, evalHuman;
  bool json = false;
  auto* eval = app.add_subcommand("eval", "score predicted labels against ground truth");
  eval->add_option("--gt", gtDir, "folder of <id>.off with ground truth")->required();
  eval->add_option("--pred", predDir, "folder of <id>.seg predictions")->required();
  eval->add_option("--gt-format", gtFormat, "labeled, psb or coseg (default: detected)")
      ->check(CLI::IsMember({"labeled", "psb", "coseg"}));
  eval->add_option("--human", evalHuman,
                   "folder of the benchmark's human segmentations (<id>/<id>_<n>.seg): score against them too");
  eval->add_flag("--json", json, "end with one JSON line");
  eval->footer("Example:\n  coseg eval --gt family/ --pred out/ --json");

  // coseg describe
  std::string describeMesh, describeOut;
  DescriptorOptions describeOptions;
  auto* describe = app.add_subcommand("describe", "write the per-face descriptors of a mesh");
  describe->add_option("mesh", describeMesh, "mesh file")->required();
  describe->add_option("-o,--out", describeOut, "output file")->required();
  describe->footer("Example:\n  coseg describe mesh.off -o mesh.desc");

  // coseg render
  std::string renderMesh, renderSeg, renderOut;
  auto* renderCmd = app.add_subcommand("render", "render a mesh coloured by its labels to PNG");
  renderCmd->add_option("mesh", renderMesh, "mesh file")->required();
  renderCmd->add_option("seg", renderSeg, ".seg file (0-based, one label per face)")->required();
  renderCmd->add_option("-o,--out", renderOut, "PNG file")->required();
  renderCmd->footer("Example:\n  coseg render mesh.off out/mesh.seg -o mesh.png");

  BenchArgs benchArgs;
  CLI::App* bench = addBenchCommand(app, benchArgs);
  app.footer("Examples:\n  coseg demo -o family/\n  coseg run family/ -k 3 -o out/ --gt family/\n"
             "  coseg <subcommand> --help\n\nExit codes (every subcommand): 0 ok, 1 bad input, 2 usage, 3 I/O, "
             "4 not enough memory, 5 solver failure, 130 / 143 interrupted (SIGINT / SIGTERM)");

  // A refused command line is one line on stderr naming the flag.
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("coseg: ") + e.what() + " (coseg --help)\n";
  });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : static_cast<int>(ExitCode::Usage);
  }
  if (*run) {
    try {
      checkPartsFlags(runOptions, extras);
    } catch (const CLI::ParseError& e) {
      std::cerr << "coseg: " << e.what() << " (coseg run --help)\n";
      return static_cast<int>(ExitCode::Usage);
    }
  }
  try {
    tbb::global_control threadLimit(tbb::global_control::max_allowed_parallelism,
                                    threads > 0 ? threads : tbb::info::default_concurrency());
    if (*demo) return runDemo(demoArgs, chatter);
    if (*run) return runRun(inputs, runOptions, runOut, runGt, threads, maxMemoryGiB, outputs, extras, chatter);
    if (*apply) return runApply(applyArgs, threads, chatter);
    if (*eval) {
      FolderEvalOptions fo;
      if (gtFormat == "labeled") fo.groundTruthFormat = LabelFormat::Labeled;
      if (gtFormat == "psb") fo.groundTruthFormat = LabelFormat::Psb;
      if (gtFormat == "coseg") fo.groundTruthFormat = LabelFormat::Coseg;
      fo.humanDir = evalHuman;
      const SetScore score = evaluateFolders(gtDir, predDir, fo);
      std::cout << formatScoreTable(score);
      if (json) std::cout << scoreToJson(score) << "\n";
      return score.failedCount > 0 ? 1 : 0;
    }
    if (*describe) {
      const Mesh mesh = loadMesh(describeMesh);
      warnOfDefects({mesh});
      const DualGraph graph = buildDualGraph(mesh);
      const FaceDescriptors d = computeDescriptors(mesh, graph, describeOptions);
      writeDescriptors(describeOut, d, descriptorOptionsText(describeOptions));
      if (!chatter.quiet)
        std::cout << "coseg describe: " << d.columns() << " descriptor columns for " << mesh.triangleCount()
                << " triangles written to " << describeOut << "\n";
      return 0;
    }
    if (*renderCmd) {
      const Mesh mesh = loadMesh(renderMesh);
      const FaceLabels labels = readLabels(renderSeg, LabelFormat::Psb, mesh.inputFaceCount);
      writePng(renderLabeledMesh(mesh, toTriangles(mesh, labels.label), RenderOptions{}), renderOut);
      if (!chatter.quiet)
        std::cout << "coseg render: wrote " << renderOut << "\n";
      return 0;
    }
    if (*bench && !benchArgs.labeled.empty())
      return runGuidedBenchCommand(benchArgs.dir, benchArgs.options, benchArgs.labeled, benchArgs.json, chatter.quiet);
    if (*bench) return runBenchCommand(benchArgs.dir, benchArgs.options, benchArgs.json, chatter.quiet);
  } catch (...) {
    return reportFailure(std::current_exception());
  }
  return 0;
}
