// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The coseg tool's subcommands, one file each (apps/<name>.cpp), all of one
// shape: a struct of the subcommand's flags, `add<Name>Command`, which
// registers the subcommand on the app with its flags bound to the struct and
// returns it, and `run<Name>`, which does the work once the line is parsed
// and returns the exit code (a library exception goes up to reportFailure).
#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "cli.hpp"
#include "coseg/bench.hpp"
#include "coseg/outputs.hpp"
#include "coseg/pipeline.hpp"

namespace coseg::cli {

/// `coseg demo`: a synthetic shape family with ground truth (apps/demo.cpp).
struct DemoArgs {
  std::string out = "coseg-demo", kind = "goblet";
  int shapes = 8, faces = 0;
  uint64_t seed = 1;
};
CLI::App* addDemoCommand(CLI::App& app, DemoArgs& args);
int runDemo(const DemoArgs& args, const Globals& globals);

/// `coseg run`: co-segment a set of meshes (apps/run.cpp).
struct RunArgs {
  std::vector<std::string> inputs;
  RunOptions options;  ///< the method's flags; --cache defaults to defaultDescriptorCacheDir()
  std::string out = "coseg-out", gt;
  OutputOptions outputs;
  double maxMemoryGiB = 0;
  /// --names, and the coarser levels of `-k 3,6`.
  std::vector<std::string> partNames;
  std::vector<int> coarser;
  /// -k as given ("" when not), and `--labeled PATH...` with its format.
  std::string clustersText;
  std::vector<std::string> labeled;
  std::string labeledFormat;
  /// --resume: keep the run's state in <out>.coseg-checkpoint/, and take up
  /// what an interrupted run of the same inputs and options kept there.
  bool resume = false;
};
CLI::App* addRunCommand(CLI::App& app, RunArgs& args);
int runRun(const RunArgs& args, const Globals& globals);

/// `coseg apply`: label new meshes with a solved set's model (apps/apply.cpp).
struct ApplyArgs {
  std::string model, out = "coseg-apply-out", cache = defaultDescriptorCacheDir();
  std::vector<std::string> inputs;
  OutputOptions outputs;
};
CLI::App* addApplyCommand(CLI::App& app, ApplyArgs& args);
int runApply(const ApplyArgs& args, const Globals& globals);

/// `coseg eval`: score predicted labels against ground truth (apps/eval.cpp).
struct EvalArgs {
  std::string gt, pred, gtFormat, human;
  bool json = false;
};
CLI::App* addEvalCommand(CLI::App& app, EvalArgs& args);
int runEval(const EvalArgs& args, const Globals& globals);

/// `coseg describe`: the per-face descriptors of a mesh (apps/describe.cpp).
struct DescribeArgs {
  std::string mesh, out;
};
CLI::App* addDescribeCommand(CLI::App& app, DescribeArgs& args);
int runDescribe(const DescribeArgs& args, const Globals& globals);

/// `coseg render`: a mesh coloured by its labels, to PNG (apps/render.cpp).
struct RenderArgs {
  std::string mesh, seg, out;
};
CLI::App* addRenderCommand(CLI::App& app, RenderArgs& args);
int runRender(const RenderArgs& args, const Globals& globals);

/// `coseg bench`: the method on every category of a labeled data set
/// (apps/bench.cpp).
struct BenchArgs {
  BenchOptions options;  ///< --cache defaults to defaultDescriptorCacheDir()
  std::string dir, json;
  std::vector<std::string> labeled;  ///< guided protocols: 1, 3, strokes
};
CLI::App* addBenchCommand(CLI::App& app, BenchArgs& args);
int runBench(const BenchArgs& args, const Globals& globals);

/// `coseg label`: the labeling page on 127.0.0.1 (apps/label.cpp, src/label).
struct LabelArgs {
  std::string family, out = "coseg-out";
  int port = 8765;
  RunOptions options;  ///< the runs' flags, as `coseg run`'s; --cache defaults to defaultDescriptorCacheDir()
  bool report = false;
};
CLI::App* addLabelCommand(CLI::App& app, LabelArgs& args);
int runLabel(const LabelArgs& args, const Globals& globals);

}  // namespace coseg::cli
