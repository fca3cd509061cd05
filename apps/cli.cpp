// SPDX-License-Identifier: GPL-3.0-or-later
// What the coseg tool's subcommands share: progress, interrupts, validators,
// the method's flags, warnings, and the one line a failure ends with.
#include "cli.hpp"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <limits>

#include <fmt/format.h>

#include "coseg/guided.hpp"
#include "coseg/outputs.hpp"
#include "coseg/version.hpp"

namespace fs = std::filesystem;

namespace coseg::cli {

namespace {

/// The signal that set gCancel (0: none yet).
volatile std::sig_atomic_t gSignal = 0;

extern "C" void onSignal(int signal) {
  if (gSignal != 0) {
    std::signal(signal, SIG_DFL);
    std::raise(signal);
    return;
  }
  gSignal = signal;
  gCancel.store(true);
}

/// "LO-HI", the default range of -k auto.
std::string defaultKRange() {
  const ClusterCountOptions d;
  return std::to_string(d.minClusters) + "-" + std::to_string(d.maxClusters);
}

}  // namespace

CancelFlag gCancel{false};

void addGlobalOptions(CLI::App& app, Globals& globals) {
  app.fallthrough();
  app.add_option("--threads", globals.threads, "worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  auto* quiet = app.add_flag("-q,--quiet", globals.chatter.quiet, "errors and warnings only: no progress, no summary");
  app.add_flag("-v,--verbose", globals.chatter.verbose, "also each mesh read, each restart and iteration, seconds per stage")
      ->excludes(quiet);
  app.set_version_flag("--version", std::string("coseg ") + version() + " (commit " + gitCommit() + ")",
                       "print the version and the commit, and exit");
}

Progress::Progress(bool quiet) : quiet_(quiet), tty_(::isatty(2)), start_(std::chrono::steady_clock::now()) {}

void Progress::operator()(const std::string& stage, int done, int total) {
  if (quiet_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (tty_) {
    constexpr int kWidth = 24;
    const int filled = total > 0 ? std::clamp(kWidth * done / total, 0, kWidth) : kWidth;
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::cerr << fmt::format("\r{:<12} [{}{}] {:>4}/{:<4} {:7.1f} s", stage, std::string(filled, '#'),
                             std::string(kWidth - filled, '.'), done, total, seconds)
              << (done == total ? "\n" : "") << std::flush;
  } else if (done == total || done == 0 || stage != last_) {
    std::cerr << fmt::format("coseg: {} {}/{}\n", stage, done, total);
  }
  last_ = stage;
}

void catchInterrupts() {
  struct sigaction action {};
  action.sa_handler = onSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

nlohmann::json optionsJson(const RunOptions& o, int threads) {
  nlohmann::json j = runOptionsJson(o);
  j["threads"] = threads;
  return j;
}

CLI::Validator seedText() {
  return CLI::Validator(
      [](std::string& text) {
        uint64_t value = 0;
        const char* end = text.data() + text.size();
        const bool digits = !text.empty() && std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
        const auto [at, ec] = std::from_chars(text.data(), end, value);
        if (!digits || ec != std::errc() || at != end)
          return "Value " + text + " is not an integer in [0, 18446744073709551615]";
        text = std::to_string(value);
        return std::string();
      },
      "UINT64");
}

CLI::Validator finiteIn(double lo, double hi, const std::string& description) {
  return CLI::Validator(
      [lo, hi](std::string& text) {
        double value = 0;
        if (!CLI::detail::lexical_cast(text, value) || !std::isfinite(value) || value < lo || value > hi)
          return hi == std::numeric_limits<double>::max()
                     ? fmt::format("Value {} is not a finite number >= {}", text, lo)
                     : fmt::format("Value {} is not a finite number in [{}, {}]", text, lo, hi);
        return std::string();
      },
      description);
}

void addMethodOptions(CLI::App* cmd, RunOptions& o) {
  // Applied as soon as it is parsed, so that the other flags, set after
  // parsing, override the preset wherever they stand on the line.
  cmd->add_option_function<std::string>(
         "--preset", [&o](const std::string& name) { applyPreset(o, parsePreset(name)); },
         "method defaults: default (coseg's) or paper (the published method as written; docs/cli.md)")
      ->check(CLI::IsMember({"default", "paper"}))
      ->trigger_on_parse();
  cmd->add_option("--seed", o.seed, "seed of every randomized step")->capture_default_str()->transform(seedText());
  cmd->add_option("--iterations", o.iterations, "maximum refinement iterations (0: initial co-segmentation only)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100));
  cmd->add_option("--restarts", o.restarts,
                  "runs with different seeds; the one whose part boundaries follow concave creases best is kept")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  cmd->add_option("--patches", o.patches.patches, "primitive patches per shape")->capture_default_str()->check(CLI::Range(2, 1000));
  cmd->add_option("--smoothness", o.refine.smoothness, "weight omega of the smoothness term (Eq. 5)")
      ->capture_default_str()
      ->check(finiteIn(0.0, std::numeric_limits<double>::max(), "FLOAT >= 0"));
  cmd->add_option("--split-merge", o.refine.splitMergeCandidates,
                  "split-and-merge moves tried per round once the iterations settle (0: the paper's iteration alone)")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  cmd->add_option("--context", o.refine.contextWeight,
                  "weight of the label context in the last refinement pass (0: off)")
      ->capture_default_str()
      ->check(finiteIn(0.0, 100.0, "FLOAT in [0 - 100]"));
  cmd->add_option_function<std::string>(
         "--auto-k-criterion",
         [&o](const std::string& name) {
           try {
             o.clusterCount.criterion = parseClusterCountCriterion(name);
           } catch (const InvalidInput& e) {
             throw CLI::ValidationError("--auto-k-criterion", e.what());
           }
         },
         "with -k auto: how candidates are compared (finest-stable, stability, eigengap; docs/cluster-count.md)")
      ->default_str(clusterCountCriterionName(o.clusterCount.criterion));
  cmd->add_option("--auto-k-resamples", o.clusterCount.resamples, "with -k auto: subsets of shapes for the stability")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--auto-k-keep", o.clusterCount.keepShapes,
                  "with -k auto: fraction of the shapes each subset for the stability keeps")
      ->capture_default_str()
      ->check(finiteIn(0.01, 1.0, "FLOAT in [0.01 - 1]"));
  cmd->add_option("--labeled-weight", o.guided.labeledWeight,
                  "with --labeled: how many times a labeled face counts in the parts' models")
      ->capture_default_str()
      ->check(finiteIn(1e-3, 1e6, "FLOAT in [0.001 - 1e6]"));
  cmd->add_option("--extra-clusters", o.guided.extraClusters,
                  "with --labeled: clusters beyond k in the unsupervised start (-1: no such start)")
      ->capture_default_str()
      ->check(CLI::Range(-1, 64));
  cmd->add_option("--transfer-samples", o.guided.transferSamples,
                  "with --labeled: geodesic samples per shape for the second start, the labeled parts carried over by "
                  "correspondence (0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxTransferSamples) & !CLI::IsMember({1}));
  cmd->add_option("--cache", o.descriptorCache, "folder to cache per-mesh descriptors in")->capture_default_str();
  cmd->add_flag_callback("--no-cache", [&o] { o.descriptorCache.clear(); }, "compute descriptors without the cache");
}

void setClusters(RunOptions& o, const std::string& text, const std::string& flag, std::vector<int>* coarser) {
  try {
    const ClusterArgument a = parseClusterArgument(text, flag);
    if (!a.coarser.empty() && !coarser) throw InvalidInput(flag + " " + text + ": one number of parts here");
    if (coarser) *coarser = a.coarser;
    o.clusters = a.clusters;
    o.clusterCount.minClusters = a.minClusters;
    o.clusterCount.maxClusters = a.maxClusters;
  } catch (const InvalidInput& e) {
    throw CLI::ValidationError(e.what());
  }
}

void addClustersOption(CLI::App* cmd, RunOptions& o, std::vector<int>& coarser, std::string& given) {
  cmd->add_option_function<std::string>(
         "-k,--clusters",
         [&o, &coarser, &given](const std::string& text) {
           given = text;
           setClusters(o, text, "-k/--clusters", &coarser);
         },
         "number of parts (2-64); several (3,6) for nested levels; or auto / auto:LO-HI to choose it (default "
         "range " + defaultKRange() + "); with --labeled, optional: the labels name the parts");
}

void warnOfDefects(const std::vector<Mesh>& meshes) {
  for (const Mesh& m : meshes) {
    const std::string line = describeDefects(m.defects);
    if (!line.empty()) std::cerr << "coseg: warning: " << m.source << ": " << line << "\n";
  }
}

void checkCacheFolder(std::string& cache) {
  if (cache.empty()) return;
  try {
    checkOutputFolder(cache);
  } catch (const IoError& e) {
    std::cerr << "coseg: warning: the descriptor cache is not usable (" << e.what() << "); going on without it\n";
    cache.clear();
  }
}

JsonLinesFile::JsonLinesFile(std::string path) : path_(std::move(path)) {
  if (!path_.empty()) writeFileAtomically(path_, "");
}

void JsonLinesFile::add(const std::string& line) {
  if (path_.empty()) return;
  lines_ += line + "\n";
  writeFileAtomically(path_, lines_);
}

void JsonLinesFile::abandon() {
  std::error_code ec;
  if (!path_.empty() && lines_.empty()) fs::remove(path_, ec);
}

int reportFailure(const std::exception_ptr& failure) {
  try {
    std::rethrow_exception(failure);
  } catch (const Cancelled&) {
    // Nothing was written: the outputs are written after the last step.
    std::cerr << "coseg: interrupted by " << (gSignal == SIGTERM ? "SIGTERM" : "SIGINT") << "; nothing written\n";
    return 128 + (gSignal != 0 ? static_cast<int>(gSignal) : SIGINT);
  } catch (const coseg::Error& e) {
    std::cerr << "coseg: " << e.what() << "\n";
    return static_cast<int>(exitCodeFor(e));
  } catch (const std::bad_alloc& e) {
    std::cerr << "coseg: not enough memory (" << e.what() << ")\n";
    return static_cast<int>(ExitCode::OutOfMemory);
  } catch (const std::exception& e) {
    std::cerr << "coseg: error: " << e.what() << "\n";
    return static_cast<int>(exitCodeFor(e));
  } catch (...) {
    std::cerr << "coseg: error: an unknown exception\n";
    return static_cast<int>(ExitCode::BadInput);
  }
}

}  // namespace coseg::cli
