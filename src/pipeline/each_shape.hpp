// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A parallel loop over the shapes of a set whose bodies run parallel work of
// their own (descriptors, patches, labeling with a model).
#include <exception>
#include <vector>

#include <tbb/parallel_for.h>

namespace coseg {

/// Runs body(i) for every i in [0, n), in parallel, and once every body has
/// ended rethrows the exception of the lowest i that threw, if any.
///
/// No exception leaves a body while the others run: an exception thrown out
/// of a TBB loop cancels its task group, and with it every parallel loop
/// nested in a body still running (the SDF's rays, the k-means restarts of
/// the patches), which then skips its remaining work without a word. A
/// cancel (Cancelled) or an error on one shape would leave another shape's
/// results half computed, and its code reading them (PSB Armadillo
/// interrupted while its patches were drawn ended in a segmentation fault).
template <typename Body>
void forEachShape(int n, const Body& body) {
  std::vector<std::exception_ptr> failure(static_cast<size_t>(n > 0 ? n : 0));
  tbb::parallel_for(0, n, [&](int i) {
    try {
      body(i);
    } catch (...) {
      failure[static_cast<size_t>(i)] = std::current_exception();
    }
  });
  for (const std::exception_ptr& f : failure)
    if (f) std::rethrow_exception(f);
}

}  // namespace coseg
