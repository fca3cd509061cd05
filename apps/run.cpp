// SPDX-License-Identifier: GPL-3.0-or-later
// `coseg run`: co-segments a set of meshes, unsupervised or guided by
// labeled shapes, and writes the labels, coseg.json and model.coseg.
#include <cmath>
#include <cstdint>
#include <iostream>
#include <optional>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "commands.hpp"
#include "coseg/checkpoint.hpp"
#include "coseg/guided.hpp"
#include "coseg/labels.hpp"
#include "coseg/memory.hpp"
#include "coseg/model.hpp"
#include "coseg/run_inputs.hpp"
#include "coseg/spread.hpp"
#include "coseg/version.hpp"

namespace coseg::cli {

namespace {

/// `coseg run --labeled PATH... [--labeled-format F]`.
void addLabeledOptions(CLI::App* run, RunArgs& a) {
  run->add_option("--labeled", a.labeled,
                  "label files or folders of them (<id>_labels.txt, <id>.seg, gt/<id>.seg; faces may be left free): "
                  "co-segment so that the set follows these parts (docs/guided.md)");
  run->add_option("--labeled-format", a.labeledFormat, "labeled, psb or coseg (default: told from each file)")
      ->check(CLI::IsMember({"labeled", "psb", "coseg"}));
}

/// The checks of -k, --names and --labeled together, before any work.
void checkPartsFlags(const RunArgs& a) {
  if (a.labeled.empty()) {
    if (a.clustersText.empty()) throw CLI::RequiredError("-k/--clusters (or --labeled)");
    return;
  }
  if (!a.clustersText.empty() && (a.options.clusters == 0 || !a.coarser.empty()))
    throw CLI::ValidationError("-k " + a.clustersText,
                               "with --labeled, -k is one number or absent: the labels name the parts");
  if (!a.partNames.empty())
    throw CLI::ValidationError("--names", "with --labeled, the parts' names come from the label files");
}

std::optional<LabelFormat> labeledFormatOf(const std::string& name) {
  if (name.empty()) return std::nullopt;
  if (name == "labeled") return LabelFormat::Labeled;
  if (name == "psb") return LabelFormat::Psb;
  return LabelFormat::Coseg;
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

/// What a checkpoint's state belongs to: the version, the options that
/// change the labels, the parts' names and levels, every input's bytes, and
/// the labels of a guided run.
std::string runKey(const RunArgs& a, const RunOptions& o, const RunInputs& shapes, const Guide& guide) {
  std::vector<std::string> parts = {version(), runOptionsJson(o).dump(), fmt::format("{}", fmt::join(a.coarser, ",")),
                                    a.labeledFormat};
  for (const std::string& name : shapes.names) parts.push_back(name);
  std::vector<std::string> files = shapes.files;
  for (const std::string& f : guide.files)
    if (!f.empty()) files.push_back(f);
  return checkpointKey(parts, files);
}

}  // namespace

CLI::App* addRunCommand(CLI::App& app, RunArgs& a) {
  a.options.descriptorCache = defaultDescriptorCacheDir();
  auto* run = app.add_subcommand("run", "co-segment a set of meshes");
  run->add_option("inputs", a.inputs,
                  "mesh files (.off .obj .ply .stl .gltf .glb), folders of them (taken in name order), or @LIST: "
                  "a text file naming one mesh file or folder per line")
      ->required();
  addClustersOption(run, a.options, a.coarser, a.clustersText);
  addLabeledOptions(run, a);
  run->add_option("-o,--out", a.out, "output folder")->capture_default_str();
  run->add_option("--gt", a.gt, "folder with ground truth (<id>_labels.txt, <id>.seg or gt/<id>.seg): score every iteration");
  run->add_flag("--render", a.outputs.render, "write a PNG per shape and a contact sheet");
  run->add_flag("--report", a.outputs.report, "write report.html (implies --render)");
  run->add_flag("--obj", a.outputs.obj, "also write <stem>.obj + <stem>.mtl, one material per part");
  run->add_option("--names", a.partNames, "a name per part, comma-separated (k names): kept in model.coseg")
      ->delimiter(',');
  run->add_option("--max-memory", a.maxMemoryGiB,
                  "GiB the run may use (0: what the machine has free); a set estimated to need more is refused")
      ->capture_default_str()
      ->check(finiteIn(0.0, 1e6, "FLOAT in [0 - 1e6]"));
  run->add_flag("--resume", a.resume,
                "keep the run's state beside the output folder (<out>.coseg-checkpoint/) as it goes, and continue "
                "an interrupted run of the same inputs and options from it: the same labels as a run never "
                "interrupted; removed when the run ends");
  addMethodOptions(run, a.options);
  // Defined last, so that its callback runs after the other flags are set,
  // and before the required inputs and -k are checked.
  run->add_flag_callback(
      "--print-defaults",
      [&a] {
        std::cout << runOptionsJson(a.options).dump(2) << "\n";
        throw CLI::Success();
      },
      "print every option of the run (the defaults, with the flags given applied) as JSON, and exit");
  run->footer("Examples:\n  coseg run family/ -k 3 -o out/ --gt family/ --report\n"
              "  coseg run chairs/ --labeled chair-labels/ -o out/\n"
              "  coseg run @chairs.txt -k 4 --obj -o chairs-out/");
  return run;
}

int runRun(const RunArgs& a, const Globals& globals) {
  // -k, --names and --labeled are refused as a usage error, as the parser
  // refuses a flag.
  try {
    checkPartsFlags(a);
  } catch (const CLI::ParseError& e) {
    std::cerr << "coseg: " << e.what() << " (coseg run --help)\n";
    return static_cast<int>(ExitCode::Usage);
  }
  const Chatter& chatter = globals.chatter;
  const int threads = globals.threads;
  RunOptions o = a.options;
  const std::vector<std::string>& partNames = a.partNames;
  // Check the output folder and every input before any heavy work.
  checkOutputFolder(a.out);
  if (!partNames.empty() && o.clusters == 0)
    throw InvalidInput("--names needs -k N: under -k auto the number of parts is known only after the run");
  if (!partNames.empty() && static_cast<int>(partNames.size()) != o.clusters)
    throw InvalidInput(fmt::format("--names gives {} names for k = {} parts", partNames.size(), o.clusters));
  RunInputs shapes;
  for (const std::string& input : a.inputs) addMeshFiles(shapes, input);
  checkRunInputs(shapes);
  warnOfDefects(shapes.meshes);
  checkCacheFolder(o.descriptorCache);
  const std::uint64_t estimate = checkRunFits(shapes.meshes, o, threads, a.maxMemoryGiB);
  if (chatter.verbose) {
    std::cerr << fmt::format("coseg: estimated peak memory {:.0f} MiB\n", static_cast<double>(estimate) / (1 << 20));
    for (const Mesh& m : shapes.meshes)
      std::cerr << fmt::format("coseg: {}: {} faces, {} triangles, {} vertices\n", m.source, m.inputFaceCount,
                               m.triangleCount(), m.vertexCount());
  }
  const SetScorer scorer = a.gt.empty() ? SetScorer() : groundTruthScorer(a.gt, shapes);
  const std::vector<Mesh>& meshes = shapes.meshes;
  const bool guided = !a.labeled.empty();
  const Guide guide = guided ? readGuide(a.labeled, shapes.names, meshes, labeledFormatOf(a.labeledFormat)) : Guide{};
  const std::optional<Checkpoint> checkpoint =
      a.resume ? std::optional<Checkpoint>(Checkpoint(checkpointFolder(a.out), runKey(a, o, shapes, guide)))
               : std::nullopt;
  const Checkpoint* kept = checkpoint ? &*checkpoint : nullptr;
  // Each process keeps the geometry of its own shapes only (docs/mpi.md);
  // the scorer of --gt reads every shape's areas in every pass.
  if (a.gt.empty()) keepOwnedGeometry(shapes, shapeSpread());
  Progress progress(chatter.quiet);
  catchInterrupts();
  CosegModel model;
  const CoSegmentation result =
      guided ? coSegmentGuided(meshes, guide, o, scorer, std::ref(progress), shapes.files, &gCancel, &model, nullptr, kept)
             : coSegment(meshes, o, scorer, std::ref(progress), shapes.files, &gCancel, &model, kept);
  if (!guided) model.names = partNames;
  OutputOptions written = a.outputs;
  if (guided) {
    written.confidence = result.confidence;
    written.extra["guided"] = guidedReportJson(guide, shapes.names, result);
  }
  written.estimatedPeakMib = static_cast<double>(estimate) / (1 << 20);
  written.model = &model;
  ClusterHierarchy hierarchy;
  if (!a.coarser.empty()) {
    hierarchy = clusterHierarchy(model.set, a.coarser);
    written.hierarchy = &hierarchy;
  }
  const nlohmann::json report = writeRunOutputs(a.out, shapes.names, meshes, result, optionsJson(o, threads), written, &gCancel);
  // The run has ended: its state goes (rank 0, once every rank is done).
  if (checkpoint && shapeSpread().rank() == 0) checkpoint->remove();
  if (chatter.verbose) printRunDetails(result);
  if (!chatter.quiet) {
    const std::string kHow =
        guided ? fmt::format(" (the parts of {} labeled shapes)", guide.labeledShapes())
               : o.clusters == 0 ? " (chosen by " + clusterCountCriterionName(result.clusterCount.criterion) + ")" : "";
    std::cout << fmt::format("coseg run: {} shapes, k = {}{}, {} iterations, {:.1f} s", meshes.size(), result.clusters, kHow,
                             result.iterations.size(), result.seconds.total);
    if (!a.gt.empty() && !result.iterations.empty() && std::isfinite(result.iterations.back().accuracy))
      std::cout << fmt::format(", accuracy {:.1f}% (initial {:.1f}%)", 100 * result.iterations.back().accuracy,
                               100 * result.initialAccuracy);
    else if (!a.gt.empty())
      std::cout << fmt::format(", accuracy {:.1f}%", 100 * result.initialAccuracy);
    const bool render = a.outputs.render || a.outputs.report;
    std::cout << "\ncoseg run: wrote " << a.out << "/ (" << meshes.size() << " .seg + .ply"
              << (a.outputs.obj ? " + .obj/.mtl" : "") << ", coseg.json, model.coseg" << (render ? ", PNG renders" : "")
              << (a.outputs.report ? ", report.html" : "")
              << (a.coarser.empty() ? "" : fmt::format(", levels k = {} as <stem>.k<K>.seg", fmt::join(a.coarser, ", ")))
              << ")\n";
  }
  for (int i : result.warned)
    std::cerr << fmt::format("coseg run: warning: {}: {:.1f}% of its area is like no labeled part (a part the labeled "
                             "shapes lack?); those faces have confidence 0 in {}.conf\n",
                             meshes[i].source, 100 * result.unlabeledShare[i], shapes.names[i]);
  const std::vector<int> vanished =
      report.contains("vanished_clusters") ? report["vanished_clusters"].get<std::vector<int>>() : std::vector<int>{};
  if (!vanished.empty())
    std::cerr << fmt::format("coseg run: warning: {} of the k = {} clusters hold at least {}% of the area; {} {} "
                             "ended (nearly) empty (coseg.json: cluster_share)\n",
                             result.clusters - static_cast<int>(vanished.size()), result.clusters, 100 * kVanishedShare,
                             vanished.size() == 1 ? "cluster" : "clusters", fmt::join(vanished, ", "));
  return 0;
}

}  // namespace coseg::cli
