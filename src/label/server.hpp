// SPDX-License-Identifier: GPL-3.0-or-later
// The labeling page's server (`coseg label`): serves a family's meshes and
// their labels on the loopback address, keeps the strokes painted in the
// page, and runs the guided co-segmentation (`coseg run --labeled`) on them.
// docs/label.md describes the page and its HTTP API.
#pragma once

#include <atomic>
#include <functional>
#include <string>

#include "coseg/pipeline.hpp"

namespace coseg {

/// What `coseg label DIR [-o OUT] [--port P]` serves, and how.
struct LabelServerOptions {
  /// The family: a folder of meshes (or one mesh file), read as `coseg run` reads it.
  std::string family;
  /// The strokes (`<out>/strokes/<id>_labels.txt`) and the runs' outputs.
  std::string out = "coseg-out";
  /// The port on 127.0.0.1; 0 takes a free one.
  int port = 8765;
  /// The URL's secret; empty draws a random one (128 bits).
  std::string token;
  /// The runs' options (the guided co-segmentation's, as `coseg run`'s).
  RunOptions run;
  /// What the runs write besides labels, as `coseg run`'s flags choose.
  bool render = false, report = false;
  /// Called once the server listens, with its URL (token included).
  std::function<void(const std::string& url)> onListening;
  /// Called for each run's lines worth a user's eye (warnings, the summary).
  std::function<void(const std::string& line)> onMessage;
};

/// Largest request body taken (64 MiB); a larger one gets 413.
constexpr std::size_t kLabelMaxBody = std::size_t(64) << 20;

/// Loads the family and serves it until `stop` becomes true (checked a few
/// times a second) or the server fails. Strokes are written to OUT as they
/// arrive; a run in progress is cancelled when the server stops.
/// \throw InvalidInput / IoError naming the file for a bad family or OUT;
///        IoError when the port cannot be bound.
void serveLabelPage(const LabelServerOptions& options, const std::atomic<bool>& stop);

}  // namespace coseg
