// SPDX-License-Identifier: GPL-3.0-or-later
// `coseg apply`: labels new meshes with the model of a solved set.
#include <chrono>
#include <iostream>
#include <limits>

#include <fmt/format.h>

#include "commands.hpp"
#include "coseg/model.hpp"
#include "coseg/run_inputs.hpp"

namespace coseg::cli {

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

int runApply(const ApplyArgs& a, const Globals& globals) {
  checkOutputFolder(a.out);
  const CosegModel model = readModel(a.model);
  RunInputs shapes;
  for (const std::string& input : a.inputs) addMeshFiles(shapes, input);
  checkRunInputs(shapes, 1);
  warnOfDefects(shapes.meshes);
  // Each process keeps the geometry of the shapes it labels (docs/mpi.md).
  keepOwnedGeometry(shapes, shapeSpread());
  std::string cache = a.cache;
  checkCacheFolder(cache);
  Progress progress(globals.chatter.quiet);
  catchInterrupts();
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<AppliedShape> applied =
      applyModel(model, shapes.meshes, shapes.files, cache, std::ref(progress), &gCancel);
  CoSegmentation result;
  OutputOptions outputs = a.outputs;
  for (const AppliedShape& s : applied) {
    result.labels.push_back(s.result.labels);
    outputs.confidence.push_back(s.result.confidence);
  }
  result.initialAccuracy = std::numeric_limits<double>::quiet_NaN();
  result.seconds.total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  outputs.extra = applyReportJson(a.model, model, shapes.names, applied);
  writeRunOutputs(a.out, shapes.names, shapes.meshes, result, optionsJson(model.options, globals.threads), outputs,
                  &gCancel);
  for (size_t i = 0; i < applied.size(); ++i)
    if (!applied[i].fits)
      std::cerr << fmt::format("coseg apply: warning: {}: its faces fit the model poorly (fit {:.3f}; the set's "
                               "shapes fit {:.3f} at least); its labels may not follow the set's parts\n",
                               shapes.meshes[i].source, applied[i].result.fit, model.set.shapeFits.front());
  if (!globals.chatter.quiet)
    std::cout << fmt::format("coseg apply: {} shapes labeled with {} (k = {}), {:.1f} s\ncoseg apply: wrote {}/ "
                             "(.seg + .ply + .conf, coseg.json)\n",
                             applied.size(), a.model, model.options.clusters, result.seconds.total, a.out);
  return 0;
}

}  // namespace coseg::cli
