// SPDX-License-Identifier: GPL-3.0-or-later
// coseg: the command-line tool's main. Thin: it registers the subcommands
// (apps/<name>.cpp), parses, runs the one given, and turns exceptions into
// one line on stderr and a non-zero exit.
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <CLI/CLI.hpp>
#include <exception>
#include <string>

#include "cli.hpp"
#include "commands.hpp"
#include "coseg/errors.hpp"

using namespace coseg::cli;

int main(int argc, char** argv) {
  CLI::App app{"coseg: unsupervised co-segmentation of a family of 3D shapes (Meng et al. 2013)"};
  app.require_subcommand(1);
  Globals globals;
  addGlobalOptions(app, globals);

  // In this order in `coseg --help`.
  DemoArgs demoArgs;
  CLI::App* demo = addDemoCommand(app, demoArgs);
  RunArgs runArgs;
  CLI::App* run = addRunCommand(app, runArgs);
  ApplyArgs applyArgs;
  CLI::App* apply = addApplyCommand(app, applyArgs);
  EvalArgs evalArgs;
  CLI::App* eval = addEvalCommand(app, evalArgs);
  DescribeArgs describeArgs;
  CLI::App* describe = addDescribeCommand(app, describeArgs);
  RenderArgs renderArgs;
  CLI::App* render = addRenderCommand(app, renderArgs);
  BenchArgs benchArgs;
  CLI::App* bench = addBenchCommand(app, benchArgs);
  LabelArgs labelArgs;
  CLI::App* label = addLabelCommand(app, labelArgs);
  app.footer("Examples:\n  coseg demo -o family/\n  coseg run family/ -k 3 -o out/ --gt family/\n"
             "  coseg label family/ -o out/\n  coseg <subcommand> --help\n\nExit codes (every subcommand): 0 ok, 1 bad input, 2 usage, 3 I/O, "
             "4 not enough memory, 5 solver failure, 130 / 143 interrupted (SIGINT / SIGTERM)");

  // A refused command line is one line on stderr naming the flag.
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("coseg: ") + e.what() + " (coseg --help)\n";
  });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : static_cast<int>(coseg::ExitCode::Usage);
  }
  try {
    tbb::global_control threadLimit(tbb::global_control::max_allowed_parallelism,
                                    globals.threads > 0 ? globals.threads : tbb::info::default_concurrency());
    if (*demo) return runDemo(demoArgs, globals);
    if (*run) return runRun(runArgs, globals);
    if (*apply) return runApply(applyArgs, globals);
    if (*eval) return runEval(evalArgs, globals);
    if (*describe) return runDescribe(describeArgs, globals);
    if (*render) return runRender(renderArgs, globals);
    if (*bench) return runBench(benchArgs, globals);
    if (*label) return runLabel(labelArgs, globals);
  } catch (...) {
    return reportFailure(std::current_exception());
  }
  return 0;
}
