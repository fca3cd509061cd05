// SPDX-License-Identifier: GPL-3.0-or-later
// The labeling page's runs: the guided co-segmentation of the family on the
// painted strokes, one at a time, in a thread of its own, with the state the
// page's progress bar follows.
#pragma once

#include <atomic>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "coseg/pipeline.hpp"
#include "label/family.hpp"

namespace coseg::label {

class Runner {
 public:
  Runner(Family& family, RunOptions options, bool render, bool report,
         std::function<void(const std::string&)> onMessage);
  /// Cancels a run in progress and waits for it.
  ~Runner();

  /// Starts a run on the strokes saved now. \return false when one is going.
  /// \throw InvalidInput when the strokes cannot guide a run (nothing
  ///        painted, a part with no painted face).
  bool start();
  void cancel();
  /// The run's state (docs/label.md, /api/run).
  nlohmann::json status();

 private:
  void run();
  void progress(const std::string& stage, int done, int total);
  void finish(const std::string& state, const std::string& error);

  Family& family_;
  RunOptions options_;
  bool render_, report_;
  std::function<void(const std::string&)> onMessage_;
  std::mutex mutex_;
  std::thread thread_;
  CancelFlag cancel_{false};
  std::string state_ = "idle", stage_, error_;
  int done_ = 0, total_ = 0, restartSteps_ = 0;
  double fraction_ = 0, seconds_ = 0;
  std::vector<std::string> warnings_;
  std::chrono::steady_clock::time_point started_;
};

}  // namespace coseg::label
