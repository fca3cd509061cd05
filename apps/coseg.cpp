// SPDX-License-Identifier: GPL-3.0-or-later
// coseg: the command-line tool. Thin: it parses flags onto the library's
// options structs, calls the library, and turns exceptions into one line on
// stderr and a non-zero exit.
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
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
#include "coseg/outputs.hpp"
#include "coseg/pipeline.hpp"
#include "coseg/render.hpp"
#include "coseg/synthetic.hpp"

namespace fs = std::filesystem;
using namespace coseg;

namespace {

/// Progress on stderr: an updating counter on a terminal, plain lines otherwise.
class Progress {
 public:
  explicit Progress(bool quiet) : quiet_(quiet), tty_(::isatty(2)) {}
  void operator()(const std::string& stage, int done, int total) {
    if (quiet_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    if (tty_) {
      std::cerr << fmt::format("\r{:<10} {:>4}/{:<4}", stage, done, total) << (done == total ? "\n" : "") << std::flush;
    } else if (done == total || done == 0 || stage != last_) {
      std::cerr << fmt::format("coseg: {} {}/{}\n", stage, done, total);
    }
    last_ = stage;
  }

 private:
  bool quiet_, tty_;
  std::mutex mutex_;
  std::string last_;
};

/// The default descriptor cache: $XDG_CACHE_HOME/coseg/descriptors, or
/// ~/.cache/coseg/descriptors; none when neither variable is set.
std::string defaultDescriptorCache() {
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) return std::string(xdg) + "/coseg/descriptors";
  if (const char* home = std::getenv("HOME"); home && *home) return std::string(home) + "/.cache/coseg/descriptors";
  return "";
}

nlohmann::json optionsJson(const RunOptions& o, int threads) {
  nlohmann::json j = runOptionsJson(o);
  j["threads"] = threads;
  return j;
}

void addMethodOptions(CLI::App* cmd, RunOptions& o) {
  // Applied as soon as it is parsed, so that the other flags, set after
  // parsing, override the preset wherever they stand on the line.
  cmd->add_option_function<std::string>(
         "--preset", [&o](const std::string& name) { applyPreset(o, parsePreset(name)); },
         "method defaults: default (coseg's) or paper (the published method as written; docs/cli.md)")
      ->check(CLI::IsMember({"default", "paper"}))
      ->trigger_on_parse();
  cmd->add_option("--seed", o.seed, "seed of every randomized step")->capture_default_str();
  cmd->add_option("--iterations", o.iterations, "maximum refinement iterations (0: initial co-segmentation only)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100));
  cmd->add_option("--restarts", o.restarts,
                  "runs with different seeds; the one whose part boundaries follow concave creases best is kept")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  cmd->add_option("--patches", o.patches.patches, "primitive patches per shape")->capture_default_str()->check(CLI::Range(2, 1000));
  cmd->add_option("--smoothness", o.refine.smoothness, "weight omega of the smoothness term (Eq. 5)")->capture_default_str();
  cmd->add_option("--split-merge", o.refine.splitMergeCandidates,
                  "split-and-merge moves tried per round once the iterations settle (0: the paper's iteration alone)")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  cmd->add_option("--context", o.refine.contextWeight,
                  "weight of the label context in the last refinement pass (0: off)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100.0));
  cmd->add_option("--cache", o.descriptorCache, "folder to cache per-mesh descriptors in")->capture_default_str();
  cmd->add_flag_callback("--no-cache", [&o] { o.descriptorCache.clear(); }, "compute descriptors without the cache");
}

int runDemo(const std::string& out, const std::string& kind, int shapes, uint64_t seed) {
  SyntheticOptions so;
  so.kind = parseSyntheticKind(kind);
  so.shapes = shapes;
  so.seed = seed;
  const auto family = syntheticFamily(so);
  writeFamily(family, out);
  std::cout << "coseg demo: wrote " << family.size() << " " << kind << " shapes (" << family.front().partNames.size()
            << " parts) to " << out << "\n";
  return 0;
}

/// `coseg bench`: the table on stdout, row by row, and the JSON Lines file.
int runBenchCommand(const std::string& dataDir, const BenchOptions& options, const std::string& jsonPath,
                    bool quiet) {
  const bool withPaper = !options.paperCsv.empty();
  const bool withHuman = !options.humanDir.empty();
  // The JSON Lines file is rewritten whole (atomically) after each
  // category, so a reader never sees a half-written line. It is created
  // empty first (an unwritable path fails at once), and removed again if
  // the run fails before its first line. The table's header comes with
  // its first row, so a refused run prints nothing on stdout.
  std::string jsonLines;
  bool headerPrinted = false;
  if (!jsonPath.empty()) writeFileAtomically(jsonPath, "");
  Progress progress(quiet);
  std::vector<BenchResult> results;
  try {
    results = runBench(
        dataDir, options,
        [&](const BenchResult& r) {
          if (!headerPrinted) std::cout << benchTableHeader(withPaper, withHuman) << std::endl;
          headerPrinted = true;
          std::cout << benchTableRow(r, withPaper, withHuman) << std::endl;
          if (!jsonPath.empty()) {
            jsonLines += benchJsonLine(r) + "\n";
            writeFileAtomically(jsonPath, jsonLines);
          }
        },
        std::ref(progress));
  } catch (...) {
    std::error_code ec;
    if (!jsonPath.empty() && jsonLines.empty()) fs::remove(jsonPath, ec);
    throw;
  }
  std::cout << benchTableMean(results, withPaper, withHuman) << std::endl;
  return 0;
}

int runRun(const std::vector<std::string>& inputs, RunOptions& o, const std::string& out, const std::string& gt,
           int threads, bool render, bool report, bool quiet) {
  // Check every input before any heavy work.
  const std::vector<std::string> files = collectMeshFiles(inputs);
  if (files.size() < 2) throw InvalidInput("co-segmentation needs at least 2 shapes; " + std::to_string(files.size()) + " given");
  std::vector<Mesh> meshes(files.size());
  std::vector<std::string> names;
  for (size_t i = 0; i < files.size(); ++i) {
    meshes[i] = loadMesh(files[i]);
    names.push_back(fs::path(files[i]).stem().string());
  }
  for (size_t i = 0; i < names.size(); ++i)
    for (size_t j = i + 1; j < names.size(); ++j)
      if (names[i] == names[j])
        throw InvalidInput(files[j] + ": two inputs are named '" + names[i] + "'; their outputs would collide");
  SetScorer scorer;
  std::vector<Eigen::VectorXi> truth;
  if (!gt.empty()) {
    truth = loadGroundTruthFor(gt, names, meshes);
    scorer = [&](const std::vector<Eigen::VectorXi>& labels) {
      return setAccuracy(meshes, truth, labels);
    };
  }
  Progress progress(quiet);
  const CoSegmentation result = coSegment(meshes, o, scorer, std::ref(progress), files);
  writeRunOutputs(out, names, meshes, result, optionsJson(o, threads), OutputOptions{render, report});
  std::cout << fmt::format("coseg run: {} shapes, k = {}, {} iterations, {:.1f} s", meshes.size(), o.clusters,
                           result.iterations.size(), result.seconds.total);
  if (!gt.empty() && !result.iterations.empty() && std::isfinite(result.iterations.back().accuracy))
    std::cout << fmt::format(", accuracy {:.1f}% (initial {:.1f}%)", 100 * result.iterations.back().accuracy,
                             100 * result.initialAccuracy);
  else if (!gt.empty())
    std::cout << fmt::format(", accuracy {:.1f}%", 100 * result.initialAccuracy);
  std::cout << "\ncoseg run: wrote " << out << "/ (" << meshes.size() << " .seg + .ply, coseg.json"
            << (render || report ? ", PNG renders" : "") << (report ? ", report.html" : "") << ")\n";
  const std::vector<int> vanished = vanishedClusters(clusterAreaShares(meshes, result.labels, o.clusters));
  if (!vanished.empty())
    std::cerr << fmt::format("coseg run: warning: {} of the k = {} clusters hold at least {}% of the area; {} {} "
                             "ended (nearly) empty (coseg.json: cluster_share)\n",
                             o.clusters - static_cast<int>(vanished.size()), o.clusters, 100 * kVanishedShare,
                             vanished.size() == 1 ? "cluster" : "clusters", fmt::join(vanished, ", "));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"coseg: unsupervised co-segmentation of a family of 3D shapes (Meng et al. 2013)"};
  app.require_subcommand(1);
  int threads = 0;
  bool quiet = false;
  app.add_option("--threads", threads, "worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  app.add_flag("-q,--quiet", quiet, "no progress on stderr");

  // coseg demo
  std::string demoOut = "coseg-demo", demoKind = "goblet";
  int demoShapes = 8;
  uint64_t demoSeed = 1;
  auto* demo = app.add_subcommand("demo", "write a synthetic shape family with ground truth");
  demo->add_option("-o,--out", demoOut, "output folder")->capture_default_str();
  demo->add_option("--kind", demoKind, "goblet, table or animal")->capture_default_str();
  demo->add_option("-n,--shapes", demoShapes, "number of shapes")->capture_default_str()->check(CLI::Range(1, 1000));
  demo->add_option("--seed", demoSeed, "seed")->capture_default_str();

  // coseg run
  RunOptions runOptions;
  runOptions.descriptorCache = defaultDescriptorCache();
  std::vector<std::string> inputs;
  std::string runOut = "coseg-out", runGt;
  bool render = false, report = false;
  auto* run = app.add_subcommand("run", "co-segment a set of meshes");
  run->add_option("inputs", inputs, "mesh files or folders of meshes (taken in name order)")->required();
  run->add_option("-k,--clusters", runOptions.clusters, "number of parts")->required()->check(CLI::Range(2, 64));
  run->add_option("-o,--out", runOut, "output folder")->capture_default_str();
  run->add_option("--gt", runGt, "folder with ground truth (<id>_labels.txt, <id>.seg or gt/<id>.seg): score every iteration");
  run->add_flag("--render", render, "write a PNG per shape and a contact sheet");
  run->add_flag("--report", report, "write report.html (implies --render)");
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

  // coseg describe
  std::string describeMesh, describeOut;
  DescriptorOptions describeOptions;
  auto* describe = app.add_subcommand("describe", "write the per-face descriptors of a mesh");
  describe->add_option("mesh", describeMesh, "mesh file")->required();
  describe->add_option("-o,--out", describeOut, "output file")->required();

  // coseg render
  std::string renderMesh, renderSeg, renderOut;
  auto* renderCmd = app.add_subcommand("render", "render a mesh coloured by its labels to PNG");
  renderCmd->add_option("mesh", renderMesh, "mesh file")->required();
  renderCmd->add_option("seg", renderSeg, ".seg file (0-based, one label per face)")->required();
  renderCmd->add_option("-o,--out", renderOut, "PNG file")->required();

  // coseg bench
  BenchOptions benchOptions;
  benchOptions.run.descriptorCache = defaultDescriptorCache();
  std::string benchDir, benchJson;
  auto* bench = app.add_subcommand("bench", "run the method on every category of a labeled data set");
  bench->add_option("data", benchDir, "folder of category folders")->required();
  bench->add_option("--categories", benchOptions.categories, "comma-separated categories")->delimiter(',');
  bench->add_option("--json", benchJson, "write JSON Lines, one object per category");
  bench->add_option("--paper", benchOptions.paperCsv, "the paper's Table 1 as CSV");
  bench->add_option("--shapes", benchOptions.maxShapes, "use only the first N shapes of each category");
  bench->add_option("--label-scheme", benchOptions.labelScheme,
                    "CSV category,part,merged_into: score against coarser ground truth (k counts the merged parts)");
  bench->add_option("--human", benchOptions.humanDir,
                    "folder of the benchmark's human segmentations (<id>/<id>_<n>.seg): score against them too");
  addMethodOptions(bench, benchOptions.run);

  CLI11_PARSE(app, argc, argv);
  try {
    tbb::global_control threadLimit(tbb::global_control::max_allowed_parallelism,
                                    threads > 0 ? threads : tbb::info::default_concurrency());
    if (*demo) return runDemo(demoOut, demoKind, demoShapes, demoSeed);
    if (*run) return runRun(inputs, runOptions, runOut, runGt, threads, render || report, report, quiet);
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
      const DualGraph graph = buildDualGraph(mesh);
      const FaceDescriptors d = computeDescriptors(mesh, graph, describeOptions);
      writeDescriptors(describeOut, d, descriptorOptionsText(describeOptions));
      std::cout << "coseg describe: " << d.columns() << " descriptor columns for " << mesh.triangleCount()
                << " triangles written to " << describeOut << "\n";
      return 0;
    }
    if (*renderCmd) {
      const Mesh mesh = loadMesh(renderMesh);
      const FaceLabels labels = readLabels(renderSeg, LabelFormat::Psb, mesh.inputFaceCount);
      writePng(renderLabeledMesh(mesh, toTriangles(mesh, labels.label), RenderOptions{}), renderOut);
      std::cout << "coseg render: wrote " << renderOut << "\n";
      return 0;
    }
    if (*bench) return runBenchCommand(benchDir, benchOptions, benchJson, quiet);
  } catch (const coseg::Error& e) {
    std::cerr << "coseg: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "coseg: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
