// SPDX-License-Identifier: GPL-3.0-or-later
#include "label/runner.hpp"

#include <fmt/format.h>

#include "coseg/errors.hpp"
#include "coseg/guided.hpp"
#include "coseg/model.hpp"
#include "coseg/outputs.hpp"

namespace coseg::label {

Runner::Runner(Family& family, RunOptions options, bool render, bool report,
               std::function<void(const std::string&)> onMessage)
    : family_(family), options_(std::move(options)), render_(render), report_(report), onMessage_(std::move(onMessage)) {}

Runner::~Runner() {
  cancel_ = true;
  if (thread_.joinable()) thread_.join();
}

bool Runner::start() {
  std::lock_guard lock(mutex_);
  if (state_ == "running") return false;
  std::string problem;
  if (!family_.readyToRun(problem)) throw InvalidInput(problem);
  if (thread_.joinable()) thread_.join();
  cancel_ = false;
  state_ = "running";
  stage_ = "starting";
  error_.clear();
  warnings_.clear();
  done_ = total_ = restartSteps_ = 0;
  fraction_ = seconds_ = 0;
  started_ = std::chrono::steady_clock::now();
  thread_ = std::thread([this] { run(); });
  return true;
}

void Runner::cancel() { cancel_ = true; }

nlohmann::json Runner::status() {
  std::lock_guard lock(mutex_);
  const double seconds =
      state_ == "running" ? std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count() : seconds_;
  return {{"state", state_},   {"stage", stage_},       {"done", done_},           {"total", total_},
          {"fraction", fraction_}, {"error", error_}, {"seconds", seconds}, {"warnings", warnings_}};
}

// The bar's share of each stage: the shapes' descriptors and patches, the
// start's restarts (an initial co-segmentation and a refinement each), then
// the guided refinement and the outputs.
void Runner::progress(const std::string& stage, int done, int total) {
  std::lock_guard lock(mutex_);
  stage_ = stage;
  done_ = done;
  total_ = total;
  const double restarts = std::max(1, options_.restarts);
  if (stage == "shapes") {
    fraction_ = 0.45 * done / std::max(1, total);
  } else if (stage.rfind("initial", 0) == 0 || stage.rfind("refine", 0) == 0) {
    if (done == total) ++restartSteps_;
    fraction_ = 0.45 + 0.4 * std::min(1.0, restartSteps_ / (2 * restarts));
  } else if (stage == "guided") {
    fraction_ = done == total ? 0.95 : 0.85;
  }
}

void Runner::finish(const std::string& state, const std::string& error) {
  std::lock_guard lock(mutex_);
  state_ = state;
  error_ = error;
  if (state == "done") fraction_ = 1;
  seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
}

void Runner::run() {
  const RunInputs& in = family_.inputs();
  try {
    // The strokes are read back from their files, as `coseg run --labeled
    // OUT/strokes` reads them, so that both give the same labels.
    const Guide guide = readGuide({family_.strokesDir()}, in.names, in.meshes, LabelFormat::Labeled);
    CosegModel model;
    const ProgressCallback progress = [this](const std::string& s, int d, int t) { this->progress(s, d, t); };
    const CoSegmentation result = coSegmentGuided(in.meshes, guide, options_, {}, progress, in.files, &cancel_, &model);
    {
      std::lock_guard lock(mutex_);
      stage_ = "writing";
    }
    OutputOptions written;
    written.render = render_;
    written.report = report_;
    written.confidence = result.confidence;
    written.extra["guided"] = guidedReportJson(guide, in.names, result);
    written.model = &model;
    writeRunOutputs(family_.out(), in.names, in.meshes, result, runOptionsJson(options_), written, &cancel_);
    std::vector<std::string> warnings;
    for (int i : result.warned)
      warnings.push_back(fmt::format("{}: {:.1f}% of its area is like no labeled part (a part the labeled shapes lack?)",
                                     in.names[i], 100 * result.unlabeledShare[i]));
    {
      std::lock_guard lock(mutex_);
      warnings_ = warnings;
    }
    family_.reloadOutputs();
    if (onMessage_) {
      onMessage_(fmt::format("coseg label: co-segmented {} shapes into {} parts in {:.1f} s; wrote {}/",
                             in.meshes.size(), result.clusters, result.seconds.total, family_.out()));
      for (const std::string& w : warnings) onMessage_("coseg label: warning: " + w);
    }
    finish("done", "");
  } catch (const Cancelled&) {
    finish("cancelled", "");
  } catch (const std::exception& e) {
    if (onMessage_) onMessage_(std::string("coseg label: run failed: ") + e.what());
    finish("failed", e.what());
  }
}

}  // namespace coseg::label
