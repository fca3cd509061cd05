// SPDX-License-Identifier: GPL-3.0-or-later
#include <string>

#include "coseg/errors.hpp"
#include "coseg/pipeline.hpp"

namespace coseg {

Preset parsePreset(const std::string& name) {
  if (name == "default") return Preset::Default;
  if (name == "paper") return Preset::Paper;
  throw InvalidInput("--preset: '" + name + "' is not a preset (default, paper)");
}

void applyPreset(RunOptions& options, Preset preset) {
  RunOptions fresh;
  fresh.clusters = options.clusters;
  fresh.seed = options.seed;
  fresh.iterations = options.iterations;
  fresh.descriptorCache = options.descriptorCache;
  if (preset == Preset::Paper) {
    // Section 6: (AGD, CF, SDF, SC) weighted (0.7, 0.7, 0.3, 0.3) in the
    // initial stage and (0.3, 0.3, 0.7, 0.7) in the refinement; Eq. 3 with
    // one global sigma; GMMs of K = 3 full-covariance components; the
    // iteration alone (no split-and-merge or refills, no label context, no
    // prior for tight clusters), one run.
    fresh.initial.weights = {0.7, 0.7, 0.3, 0.3, 0.0, 0.0};
    fresh.initial.scaleNeighbor = 0;
    fresh.refine.weights = {0.3, 0.3, 0.7, 0.7, 0.0, 0.0};
    fresh.refine.gmm.components = 3;
    fresh.refine.splitMergeCandidates = 0;
    fresh.refine.refillShare = 0;
    fresh.refine.contextWeight = 0;
    fresh.refine.tightnessPrior = 0;
    fresh.restarts = 1;
  }
  options = fresh;
}

}  // namespace coseg
