// SPDX-License-Identifier: GPL-3.0-or-later
// `coseg eval`: scores folders of predicted labels against ground truth.
#include <iostream>

#include "commands.hpp"
#include "coseg/eval.hpp"
#include "coseg/eval_folders.hpp"

namespace coseg::cli {

CLI::App* addEvalCommand(CLI::App& app, EvalArgs& a) {
  auto* eval = app.add_subcommand("eval", "score predicted labels against ground truth");
  eval->add_option("--gt", a.gt, "folder of <id>.off with ground truth")->required();
  eval->add_option("--pred", a.pred, "folder of <id>.seg predictions")->required();
  eval->add_option("--gt-format", a.gtFormat, "labeled, psb or coseg (default: detected)")
      ->check(CLI::IsMember({"labeled", "psb", "coseg"}));
  eval->add_option("--human", a.human,
                   "folder of the benchmark's human segmentations (<id>/<id>_<n>.seg): score against them too");
  eval->add_flag("--json", a.json, "end with one JSON line");
  eval->footer("Example:\n  coseg eval --gt family/ --pred out/ --json");
  return eval;
}

int runEval(const EvalArgs& a, const Globals&) {
  FolderEvalOptions fo;
  if (a.gtFormat == "labeled") fo.groundTruthFormat = LabelFormat::Labeled;
  if (a.gtFormat == "psb") fo.groundTruthFormat = LabelFormat::Psb;
  if (a.gtFormat == "coseg") fo.groundTruthFormat = LabelFormat::Coseg;
  fo.humanDir = a.human;
  const SetScore score = evaluateFolders(a.gt, a.pred, fo);
  std::cout << formatScoreTable(score);
  if (a.json) std::cout << scoreToJson(score) << "\n";
  return score.failedCount > 0 ? 1 : 0;
}

}  // namespace coseg::cli
