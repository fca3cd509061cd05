// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/common_options.hpp"

#include "coseg/errors.hpp"

namespace coseg {

void validateCommonOptions(const CommonOptions& options, int minClusters, const std::string& where) {
  if (options.clusters < minClusters)
    throw InvalidInput(where + ": the number of parts k (--clusters) must be at least " + std::to_string(minClusters) +
                       ", got " + std::to_string(options.clusters));
  if (options.iterations < 0 || options.iterations > 100)
    throw InvalidInput(where + ": --iterations must be in [0, 100], got " + std::to_string(options.iterations));
}

}  // namespace coseg
